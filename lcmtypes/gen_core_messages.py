#!/usr/bin/python3
"""The control core's view of the .lcm files: fixed-size structs and the codec's field lists.

The .lcm files in this folder are the one definition of every message. The core (target/) must
not see lcm-gen's C++ (std::string, std::vector, lcm's headers), so this script writes, from the
.lcm files of the types the core speaks, two headers into the build tree:

  rrr/core/messages_generated.hpp   one plain struct per type, in rrr::core::msg: the type's
                                    name in CamelCase without `_t` (encoder_feedback_t ->
                                    EncoderFeedback), its fields in file order with the same
                                    names and integer types (fixed arrays as std::array), its
                                    `const` declarations as static constexpr members, and the
                                    .lcm file's comments;
  rrr/wire/lcm_fields_generated.hpp rrr::wire::detail::Fields<X>, the list of X's fields in file
                                    order, from which rrr/wire/lcm_codec.hpp derives encoding,
                                    decoding, the size and the fingerprint.

Only what the core can hold is accepted: int8_t, int16_t, int32_t and int64_t fields, scalars or
one-dimensional arrays of a size written as a decimal number. Anything else (a double, a string,
a variable-length array, a type lcm-gen does not know, a missing ';') is refused with
"file:line: error: why" and nothing is written, so the build stops there.

Usage: gen_core_messages.py --out <include dir> <type>.lcm...
Run by CMake (lcmtypes/core_messages.cmake) for the x86 build and for each cross build; the
bit-for-bit tests against lcm-gen are tests/target/test_wire.cpp.
"""

import os
import re
import sys

# The primitive types lcm-gen knows, and of those the ones the core's structs may hold.
LCM_PRIMITIVES = {"int8_t", "int16_t", "int32_t", "int64_t", "byte", "boolean", "float",
                  "double", "string"}
CORE_INTEGERS = {"int8_t": 8, "int16_t": 16, "int32_t": 32, "int64_t": 64}
CORE_INTEGER_LIST = ", ".join(CORE_INTEGERS)
NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
DECIMAL = re.compile(r"(0|[1-9][0-9]*)\Z")
INTEGER = re.compile(r"-?(0|[1-9][0-9]*|0[xX][0-9a-fA-F]+)\Z")
WORD = re.compile(r"[A-Za-z0-9_.-]+|.")  # a name, a number or one punctuation character


class SchemaError(Exception):
    def __init__(self, path, line, why):
        super().__init__(f"{path}:{line}: error: {why}")


class Token:
    def __init__(self, text, line):
        self.text = text
        self.line = line


class Source:
    """The tokens of one .lcm file, and its comments by line (own-line or trailing)."""

    def __init__(self, path):
        self.path = path
        with open(path, encoding="utf-8") as f:
            text = f.read()
        self.tokens = []
        self.own_line_comments = {}  # line -> text of a comment alone on its line
        self.trailing_comments = {}  # line -> text of a comment after code
        self._lex(text)
        self.pos = 0

    def _lex(self, text):
        line = 1
        i = 0
        line_has_code = False
        while i < len(text):
            c = text[i]
            if c == "\n":
                line += 1
                line_has_code = False
                i += 1
            elif c.isspace():
                i += 1
            elif text.startswith("//", i):
                end = text.find("\n", i)
                end = len(text) if end < 0 else end
                body = text[i + 2:end].strip()
                if body.endswith("\\"):
                    raise SchemaError(self.path, line, "a comment ends in '\\', which would carry "
                                      "the generated C++ comment over into the next line")
                target = self.trailing_comments if line_has_code else self.own_line_comments
                target[line] = body
                i = end
            elif text.startswith("/*", i):
                end = text.find("*/", i + 2)
                if end < 0:
                    raise SchemaError(self.path, line, "comment opened with '/*' is never closed")
                body = text[i + 2:end]
                for k, part in enumerate(body.split("\n")):
                    part = part.strip().lstrip("*").strip()
                    if part:
                        self.own_line_comments[line + k] = part
                line += body.count("\n")
                i = end + 2
            else:
                m = WORD.match(text, i)
                self.tokens.append(Token(m.group(0), line))
                line_has_code = True
                i = m.end()

    def peek(self):
        return self.tokens[self.pos] if self.pos < len(self.tokens) else None

    def line(self):
        t = self.peek()
        return t.line if t else (self.tokens[-1].line if self.tokens else 1)

    def next(self, what):
        t = self.peek()
        if t is None:
            raise SchemaError(self.path, self.line(), f"expected {what}, found the end of the file")
        self.pos += 1
        return t

    def expect(self, text, after):
        t = self.peek()
        if t is None or t.text != text:
            found = "the end of the file" if t is None else f"'{t.text}'"
            # A missing ';' is reported on the line that lacks it, not on the next token's.
            line = self.tokens[self.pos - 1].line if text == ";" and self.pos > 0 else self.line()
            raise SchemaError(self.path, line, f"expected '{text}' {after}, found {found}")
        self.pos += 1
        return t

    def name(self, what):
        t = self.next(what)
        if not NAME.match(t.text):
            raise SchemaError(self.path, t.line, f"expected {what}, found '{t.text}'")
        return t

    def comment_before(self, line):
        """The own-line comments directly above `line`, top first."""
        lines = []
        k = line - 1
        while k in self.own_line_comments:
            lines.insert(0, self.own_line_comments[k])
            k -= 1
        return lines


class Field:
    def __init__(self, line, type_, name, size, doc, trailing):
        self.line = line
        self.type = type_
        self.name = name
        self.size = size  # None for a scalar, else the array's length as written (decimal)
        self.doc = doc
        self.trailing = trailing


class Constant:
    def __init__(self, line, type_, name, value, doc, trailing):
        self.line = line
        self.type = type_
        self.name = name
        self.value = value
        self.doc = doc
        self.trailing = trailing


class Struct:
    def __init__(self, path, package, name, doc):
        self.path = path
        self.package = package
        self.name = name
        self.doc = doc
        self.fields = []
        self.constants = []

    @property
    def core_name(self):
        return "".join(part.capitalize() for part in self.name[:-2].split("_"))


def check_type(src, tok):
    if tok.text not in LCM_PRIMITIVES:
        if NAME.match(tok.text):
            raise SchemaError(src.path, tok.line,
                              f"unknown type '{tok.text}' (the core's messages hold only "
                              f"{CORE_INTEGER_LIST})")
        raise SchemaError(src.path, tok.line, f"expected a type, found '{tok.text}'")
    if tok.text not in CORE_INTEGERS:
        raise SchemaError(src.path, tok.line,
                          f"type '{tok.text}' cannot be held by the core's fixed-point, "
                          f"allocation-free structs (only {CORE_INTEGER_LIST})")


def parse_constant(src, st):
    first = src.expect("const", "")
    type_tok = src.next("a constant's type")
    check_type(src, type_tok)
    while True:
        name_tok = src.name("a constant's name")
        src.expect("=", f"after constant '{name_tok.text}'")
        value_tok = src.next(f"the value of '{name_tok.text}'")
        if not INTEGER.match(value_tok.text):
            raise SchemaError(src.path, value_tok.line,
                              f"constant '{name_tok.text}': '{value_tok.text}' is not an integer")
        value = int(value_tok.text, 0)
        bits = CORE_INTEGERS[type_tok.text]
        if not -(1 << (bits - 1)) <= value < (1 << (bits - 1)):
            raise SchemaError(src.path, value_tok.line,
                              f"constant '{name_tok.text}' = {value_tok.text} does not fit "
                              f"{type_tok.text}")
        if any(c.name == name_tok.text for c in st.constants):
            raise SchemaError(src.path, name_tok.line, f"constant '{name_tok.text}' is declared twice")
        st.constants.append(Constant(first.line, type_tok.text, name_tok.text, value_tok.text,
                                     src.comment_before(first.line),
                                     src.trailing_comments.get(name_tok.line)))
        t = src.peek()
        if t is not None and t.text == ",":
            src.next(",")
            continue
        src.expect(";", f"after constant '{name_tok.text}'")
        return


def parse_field(src, st):
    type_tok = src.next("a field's type")
    check_type(src, type_tok)
    name_tok = src.name("a field's name")
    size = None
    t = src.peek()
    if t is not None and t.text == "[":
        src.next("[")
        size_tok = src.next(f"the size of '{name_tok.text}'")
        if not DECIMAL.match(size_tok.text):
            raise SchemaError(src.path, size_tok.line,
                              f"field '{name_tok.text}': size '{size_tok.text}' is not a decimal "
                              f"number (the core's messages have fixed sizes only)")
        if int(size_tok.text) == 0:
            raise SchemaError(src.path, size_tok.line, f"field '{name_tok.text}': an array of size 0")
        size = size_tok.text
        src.expect("]", f"after the size of '{name_tok.text}'")
        t = src.peek()
        if t is not None and t.text == "[":
            raise SchemaError(src.path, t.line,
                              f"field '{name_tok.text}': only one-dimensional arrays are supported")
    t = src.peek()
    if t is not None and t.text == ",":
        raise SchemaError(src.path, t.line,
                          f"field '{name_tok.text}': declare one field per statement")
    src.expect(";", f"after field '{name_tok.text}'")
    if any(f.name == name_tok.text for f in st.fields):
        raise SchemaError(src.path, name_tok.line, f"field '{name_tok.text}' is declared twice")
    st.fields.append(Field(type_tok.line, type_tok.text, name_tok.text, size, src.comment_before(type_tok.line),
                           src.trailing_comments.get(name_tok.line)))


def parse(path):
    src = Source(path)
    src.expect("package", "at the start of the file")
    package = src.name("the package's name").text
    src.expect(";", f"after 'package {package}'")
    struct_tok = src.expect("struct", "after the package")
    name_tok = src.name("the struct's name")
    st = Struct(path, package, name_tok.text, src.comment_before(struct_tok.line))
    expected = os.path.splitext(os.path.basename(path))[0]
    if st.name != expected:
        raise SchemaError(path, name_tok.line,
                          f"struct '{st.name}' in a file named for '{expected}' (one type per file)")
    if not st.name.endswith("_t"):
        raise SchemaError(path, name_tok.line, f"struct '{st.name}': type names end in '_t'")
    src.expect("{", f"after 'struct {st.name}'")
    while True:
        t = src.peek()
        if t is None:
            raise SchemaError(path, src.line(), f"struct '{st.name}' is never closed with '}}'")
        if t.text == "}":
            src.next("}")
            break
        if t.text == "const":
            parse_constant(src, st)
        else:
            parse_field(src, st)
    t = src.peek()
    if t is not None and t.text == ";":
        src.next(";")
    t = src.peek()
    if t is not None:
        raise SchemaError(path, t.line, f"'{t.text}' after the struct (one type per file)")
    if not st.fields:
        raise SchemaError(path, name_tok.line, f"struct '{st.name}' has no field")
    names = {f.name for f in st.fields}
    for c in st.constants:
        if c.name in names:
            raise SchemaError(path, name_tok.line, f"'{c.name}' is both a field and a constant")
    return st


def comment_lines(lines, indent):
    return [f"{indent}// {line}".rstrip() for line in lines]


def rel(path):
    """The .lcm file as the comments name it: lcmtypes/<file>."""
    return "lcmtypes/" + os.path.basename(path)


def members(items, declare):
    """Declarations of fields or constants with their comments; a blank line of the .lcm file
    between two of them (a new group) is kept."""
    out = []
    previous = None
    for item in items:
        if previous is not None and item.line - len(item.doc) > previous.line + 1:
            out.append("")
        out += comment_lines(item.doc, "  ")
        out.append(declare(item) + (f"  // {item.trailing}" if item.trailing else ""))
        previous = item
    return out


def declare_field(f):
    if f.size is None:
        return f"  {f.type} {f.name} = 0;"
    return f"  std::array<{f.type}, {f.size}> {f.name}{{}};"


def declare_constant(c):
    return f"  static constexpr {c.type} {c.name} = {c.value};"


def struct_header(structs):
    out = [
        "// Generated by lcmtypes/gen_core_messages.py from the .lcm file named at each struct: do",
        "// not edit, edit the .lcm file. The core's plain, allocation-free view of each message;",
        "// the hand-written rest (channel names) is in rrr/core/messages.hpp, which the core",
        "// includes.",
        "#pragma once",
        "",
        "#include <array>",
        "#include <cstdint>",
        "",
        "namespace rrr::core::msg {",
    ]
    for st in structs:
        out.append("")
        out += comment_lines(st.doc, "")
        out.append(f"// From {rel(st.path)} ({st.package}.{st.name}).")
        out.append(f"struct {st.core_name} {{")
        out += members(st.fields, declare_field)
        if st.constants:
            out.append("")
            out += members(st.constants, declare_constant)
        out.append("};")
    out += ["", "}  // namespace rrr::core::msg", ""]
    return "\n".join(out)


def fields_header(structs):
    out = [
        "// Generated by lcmtypes/gen_core_messages.py from the .lcm files: do not edit, edit the",
        "// .lcm file. The one list of each message's fields, in the order of its .lcm file:",
        "// apply(m, f) calls f(name, field) for every field. rrr/wire/lcm_codec.hpp derives the",
        "// encoding, the decoding, the size and the fingerprint from it.",
        "#pragma once",
        "",
        '#include "rrr/core/messages_generated.hpp"',
        "",
        "namespace rrr::wire::detail {",
        "",
        "template <class X>",
        "struct Fields;",
    ]
    for st in structs:
        out += [
            "",
            f"// {rel(st.path)}",
            "template <>",
            f"struct Fields<core::msg::{st.core_name}> {{",
            "  template <class M, class F>",
            "  static constexpr void apply(M& m, F& f) {",
        ]
        out += [f'    f("{f.name}", m.{f.name});' for f in st.fields]
        out += ["  }", "};"]
    out += ["", "}  // namespace rrr::wire::detail", ""]
    return "\n".join(out)


def write(path, text):
    """Replaces the file only if its text changes, so that what includes it is not rebuilt."""
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            if f.read() == text:
                return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv):
    if len(argv) < 3 or argv[0] != "--out":
        print("usage: gen_core_messages.py --out <include dir> <type>.lcm...", file=sys.stderr)
        return 2
    out_dir, paths = argv[1], argv[2:]
    try:
        structs = [parse(p) for p in paths]
    except SchemaError as e:
        print(e, file=sys.stderr)
        return 1
    except OSError as e:
        print(f"{e.filename}: error: {e.strerror}", file=sys.stderr)
        return 1
    seen = {}
    for st in structs:
        if st.core_name in seen:
            print(f"{st.path}:1: error: '{st.name}' is also given as {seen[st.core_name]}",
                  file=sys.stderr)
            return 1
        seen[st.core_name] = st.path
    write(os.path.join(out_dir, "rrr", "core", "messages_generated.hpp"), struct_header(structs))
    write(os.path.join(out_dir, "rrr", "wire", "lcm_fields_generated.hpp"), fields_header(structs))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
