#!/bin/sh
# What the README and the excerpt's SOURCE.md say about the bundled EuRoC
# excerpt must be what its files hold (frames, span), and the README's claim
# that live builds the headless graph must carry its condition (--queue).
#   docs_check.sh REPO_ROOT
set -eu
root=$1
csv="$root/assets/euroc_v1_01_excerpt/mav0/cam0/data.csv"
frames=$(grep -vc '^#' "$csv")
first=$(grep -v '^#' "$csv" | head -n 1 | cut -d, -f1)
last=$(grep -v '^#' "$csv" | tail -n 1 | cut -d, -f1)
span=$(awk -v a="$first" -v b="$last" 'BEGIN { printf "%.2f", (b - a) / 1e9 }')
echo "excerpt: $frames frames, $span s from the first to the last"
status=0
for doc in "$root/README.md" "$root/assets/euroc_v1_01_excerpt/SOURCE.md"; do
  text=$(tr '\n' ' ' <"$doc")
  echo "$text" | grep -q "first $frames frames" ||
    { echo "FAIL: $doc does not say 'first $frames frames'"; status=1; }
  echo "$text" | grep -q "$span s from the first to the last" ||
    { echo "FAIL: $doc does not say '$span s from the first to the last'"; status=1; }
done
tr '\n' ' ' <"$root/README.md" | grep -q 'same `graph_digest`.*only while processing keeps up.*--queue' ||
  { echo "FAIL: README's graph_digest claim lacks its condition (--queue)"; status=1; }
exit $status
