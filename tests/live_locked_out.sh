#!/bin/sh
# microsnap live locked out (a key on the receiver, none on the sender): it
# maps no frame, stops after --idle seconds without an accepted datagram, and
# exits 1 naming the reason.  Whatever loopback loses, no frame can be mapped.
# (--idle counts from the start when nothing is accepted: 8 s leave the sender
# time to start and send on a slow machine, whose datagrams the reason counts.)
#   live_locked_out.sh MICROSNAP MICROSNAP_SEND IMAGE_DIR PORT WORKDIR
set -eu
. "$(dirname "$0")/live_listening.sh"
microsnap=$1 send=$2 images=$3 port=$4 work=$5
rm -rf "$work"
mkdir -p "$work"
head -c 32 /dev/urandom >"$work/stream.key"
"$microsnap" live --port "$port" --key-file "$work/stream.key" --idle 8 --quiet \
  >"$work/live.json" 2>"$work/live.err" &
live=$!
wait_until_listening "$work/live.err" "$live"  # the socket is bound
"$send" --images "$images" --to "127.0.0.1:$port" --fps 20 --quiet
status=0
wait $live || status=$?
cat "$work/live.err"
[ "$status" -eq 1 ] || { echo "FAIL: exit $status, expected 1"; exit 1; }
grep -q "error: no frame was mapped: .*datagrams without a tag" "$work/live.err" ||
  { echo "FAIL: the reason is not named"; exit 1; }
grep -q '"frames": 0,' "$work/live.json" || { echo "FAIL: no summary"; exit 1; }
