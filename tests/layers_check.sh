#!/usr/bin/env bash
# The layers, checked: every folder holding sources has a README whose
# "Project includes:" line names the folders (`graph/`, `app/stream/`) its
# files may include besides their own; "none": their own only.  Every
# #include "X/..." of a project folder X must be allowed by it.
#   tests/layers_check.sh ROOT     (exit 0, or 1 naming FILE:LINE and the rule)
set -euo pipefail
root=${1:?usage: layers_check.sh ROOT}
cd "$root"
status=0
layers='features|graph|place|net|ui|app'
for dir in $(find features graph place net ui app -name '*.h' -o -name '*.cpp' 2>/dev/null |
  xargs -r -n1 dirname | sort -u); do
  readme="$dir/README.md"
  rule=$(grep -m1 '^Project includes:' "$readme" 2>/dev/null || true)
  if [ -z "$rule" ]; then
    echo "$dir/: no README.md with a 'Project includes:' line"
    status=1
    continue
  fi
  allowed=("$dir/")
  for a in $(echo "$rule" | grep -o '`[a-z_/]*/`' | tr -d '`'); do allowed+=("$a"); done
  for file in "$dir"/*.h "$dir"/*.cpp; do
    [ -e "$file" ] || continue
    while IFS=: read -r line path; do
      ok=0
      for a in "${allowed[@]}"; do
        case "$path" in "$a"*) ok=1 ;; esac
      done
      if [ $ok -eq 0 ]; then
        echo "$file:$line: includes $path, which $readme does not allow ($rule)"
        status=1
      fi
    done < <(grep -n -E "^#include \"($layers)/" "$file" | sed -E 's/^([0-9]+):#include "([^"]*)".*/\1:\2/')
  done
done
[ $status -eq 0 ] && echo "every include keeps to its folder's rule"
exit $status
