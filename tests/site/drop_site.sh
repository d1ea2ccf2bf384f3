#!/usr/bin/env bash
# A program that ignores the site: runs $DROP_SITE_PROGRAM with these arguments less
# `--site FILE` (the twin of site_programs, which must then fail).
args=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--site" ]; then shift 2; continue; fi
  args+=("$1")
  shift
done
exec "$DROP_SITE_PROGRAM" "${args[@]}"
