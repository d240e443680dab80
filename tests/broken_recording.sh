#!/bin/sh
# A recording broken on purpose: a garbled row, a row out of time order, a row
# naming a missing image, and a truncated image.  Replay must name each
# (file and line, or file), replay the rest, and exit 1.
#   broken_recording.sh MICROSNAP GOOD_RECORDING WORKDIR
set -eu
microsnap=$1 good=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
cp -r "$good" "$work/rec"
csv="$work/rec/mav0/cam0/data.csv"
printf '%s\n' 'garbage,row' >>"$csv"                                      # line 8
printf '%s\n' '1403715273312143104,1403715273312143104.png' >>"$csv"      # line 9: time goes back
printf '%s\n' '1403715273562142976,missing.png' >>"$csv"                  # line 10
head -c 100 "$good/mav0/cam0/data/1403715273362142976.png" \
  >"$work/rec/mav0/cam0/data/1403715273362142976.png"                     # a truncated PNG

set +e
"$microsnap" replay "$work/rec" --fast --quiet --no-progress >"$work/out.json" 2>"$work/err.txt"
code=$?
set -e
cat "$work/err.txt"
cat "$work/out.json"
status=0
expect() {
  grep -q -- "$1" "$2" || { echo "FAIL: expected '$1' in $(basename "$2")"; status=1; }
}
[ $code -eq 1 ] || { echo "FAIL: exit code $code, expected 1"; status=1; }
expect "data.csv:8: " "$work/err.txt"
expect "data.csv:9: " "$work/err.txt"
expect "missing.png" "$work/err.txt"
expect "1403715273362142976.png\|not a decodable image" "$work/err.txt"
expect '"frames": 5,' "$work/out.json"   # the 6 good rows, less the truncated image
exit $status
