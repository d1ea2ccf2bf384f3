# cmake -DIN=page.html -DOUT=page.cpp -P embed_page.cmake: the page as a C++ string, in pieces
# of at most 16 kB (the longest string literal every compiler takes).
file(READ ${IN} page)
string(LENGTH "${page}" n)
set(out "// Generated from host/view/page/view.html by embed_page.cmake: do not edit.\n")
string(APPEND out "#include \"rrr/view/view_node.hpp\"\nnamespace rrr::view {\nconst char* const kPageHtml =\n")
set(i 0)
while(i LESS n)
  string(SUBSTRING "${page}" ${i} 16000 piece)
  string(APPEND out "R\"rrrpage(${piece})rrrpage\"\n")
  math(EXPR i "${i} + 16000")
endwhile()
string(APPEND out ";\n}  // namespace rrr::view\n")
file(WRITE ${OUT} "${out}")
