#!/bin/sh
# A keyed receiver binds each session to its nonce: a keyed sender that does
# not read answers (--one-way) is refused by name, unless the receiver allows
# unbound senders.  Whatever loopback loses, the first run maps no frame; the
# second maps some (6 frames, each of 3-4 datagrams).
#   live_unbound.sh MICROSNAP MICROSNAP_SEND IMAGE_DIR PORT WORKDIR
set -eu
. "$(dirname "$0")/live_listening.sh"
microsnap=$1 send=$2 images=$3 port=$4 work=$5
rm -rf "$work"
mkdir -p "$work"
head -c 32 /dev/urandom >"$work/stream.key"
run() {  # run EXPECTED_STATUS [LIVE OPTIONS...]
  expected=$1
  shift
  "$microsnap" live --port "$port" --key-file "$work/stream.key" --idle 3 --quiet "$@" \
    >"$work/live.json" 2>"$work/live.err" &
  live=$!
  wait_until_listening "$work/live.err" "$live"
  "$send" --images "$images" --to "127.0.0.1:$port" --key-file "$work/stream.key" --fps 20 \
    --one-way --quiet
  status=0
  wait $live || status=$?
  cat "$work/live.err"
  [ "$status" -eq "$expected" ] || { echo "FAIL: exit $status, expected $expected"; exit 1; }
}
run 1
grep -q "error: no frame was mapped: .*keyed datagrams not bound to this receiver" \
  "$work/live.err" || { echo "FAIL: the reason is not named"; exit 1; }
run 0 --allow-unbound
grep -q '"unbound": 0,' "$work/live.json" || { echo "FAIL: unbound datagrams counted"; exit 1; }
echo "ok: refused unbound, then taken with --allow-unbound"
