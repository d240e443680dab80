#!/bin/sh
# microsnap-send's image-folder source (no gyroscope) into microsnap live: the
# frames arrive scaled to fit 640x480 with their aspect kept (752x480 EuRoC
# frames: 640x409), and the receiver says the sender has no gyro.
# (A deep queue: this is about the source, not about overload, which newest-wins
# handles by dropping; slow sanitizer builds would otherwise drop a frame.)
# Loopback may lose a datagram on a busy machine: every frame the receiver
# completed must be mapped, not all 6 must arrive.
#   live_images.sh MICROSNAP MICROSNAP_SEND IMAGE_DIR PORT WORKDIR
set -eu
. "$(dirname "$0")/live_listening.sh"
microsnap=$1 send=$2 images=$3 port=$4 work=$5
rm -rf "$work"
mkdir -p "$work"
"$microsnap" live --port "$port" --queue 100 --idle 20 --quiet >"$work/live.json" 2>"$work/live.err" &
live=$!
wait_until_listening "$work/live.err" "$live"  # the socket is bound
"$send" --images "$images" --to "127.0.0.1:$port" --fps 20 --name folder-test
live_status=0
wait $live || live_status=$?
cat "$work/live.err" "$work/live.json"
status=0
field() { grep -o "\"$1\": [^,}]*" "$work/live.json" | head -1 | sed 's/.*: //'; }
frames=$(field frames) complete=$(field frames_complete)
[ "$live_status" -eq 0 ] || { echo "FAIL: microsnap live exited $live_status"; status=1; }
[ "${frames:-0}" -ge 1 ] && [ "${frames:-0}" -le 6 ] || { echo "FAIL: $frames frames mapped"; status=1; }
[ "$frames" = "$complete" ] || { echo "FAIL: $complete frames received, $frames mapped"; status=1; }
grep -q '"width": 640, "height": 409' "$work/live.json" || { echo "FAIL: not 640x409 (752x480 scaled, aspect kept)"; status=1; }
grep -q "has no gyroscope" "$work/live.err" || { echo "FAIL: no-gyro warning missing"; status=1; }
grep -q '"sender_name": "folder-test"' "$work/live.json" || { echo "FAIL: sender name"; status=1; }
exit $status
