#!/bin/sh
# The link check on a scratch tree with one good and one broken link: it must exit 1 and name the
# broken one (and only it).
set -u
py=$1
check=$2
d=$(mktemp -d) || exit 2
trap 'rm -rf "$d"' EXIT
mkdir -p "$d/docs"
printf '# Top\n[good](docs/page.md#a-heading) [bad](docs/none.md)\n' > "$d/README.md"
printf '# A heading\n' > "$d/docs/page.md"
out=$("$py" "$check" "$d")
rc=$?
echo "$out"
[ "$rc" -eq 1 ] || { echo "expected exit 1, got $rc"; exit 1; }
echo "$out" | grep -q 'README.md:2: docs/none.md: no such file' || { echo "broken link not named"; exit 1; }
echo "$out" | grep -q '2 relative links in 2 pages, 1 broken' || { echo "wrong count"; exit 1; }
echo "docs_links_twin: the check fails on a broken link, as it must"
