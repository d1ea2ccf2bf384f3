#!/usr/bin/env python3
"""Every relative link in README.md and docs/*.md resolves: a file or folder of the tree, and for
a link with an anchor into a Markdown file, a heading of that file. Exit 1 naming each broken
link; exit 1 too if it found no link at all (a check that checks nothing)."""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
pages = [root / "README.md"] + sorted((root / "docs").glob("*.md"))
link = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
fence = re.compile(r"^\s*(```|~~~)")


def anchors(md: pathlib.Path) -> set:
    out = set()
    in_code = False
    for line in md.read_text(encoding="utf-8").splitlines():
        if fence.match(line):
            in_code = not in_code
            continue
        if in_code or not line.startswith("#"):
            continue
        title = line.lstrip("#").strip().lower()
        slug = re.sub(r"[^\w\- ]", "", title).replace(" ", "-")
        out.add(slug)
    return out


broken, checked = [], 0
for page in pages:
    in_code = False
    for n, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        if fence.match(line):
            in_code = not in_code
            continue
        if in_code:
            continue
        for target in link.findall(line):
            if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                continue  # a URL, or an anchor in the same page
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve()
            checked += 1
            if not dest.exists():
                broken.append(f"{page.relative_to(root)}:{n}: {target}: no such file")
            elif anchor and dest.suffix == ".md" and anchor.lower() not in anchors(dest):
                broken.append(f"{page.relative_to(root)}:{n}: {target}: no heading '#{anchor}'")
for b in broken:
    print(b)
print(f"docs_links: {checked} relative links in {len(pages)} pages, {len(broken)} broken")
sys.exit(1 if broken or checked == 0 else 0)
