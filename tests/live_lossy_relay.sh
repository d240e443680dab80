#!/bin/sh
# microsnap-send -> microsnap relay (5% random loss each way) -> microsnap live,
# keyed: every frame the sender sent is accounted for (complete, dropped by
# cause, or unseen), none is corrupted, and the answers worked through the
# relay (the session bound, reports measured the loss, parity rebuilt
# fragments).  How many frames arrive depends on the machine's load, so it is
# printed, not asserted.
#   live_lossy_relay.sh MICROSNAP MICROSNAP_SEND SCRIPT LIVE_PORT RELAY_PORT WORKDIR
set -eu
. "$(dirname "$0")/live_listening.sh"
microsnap=$1 send=$2 script=$3 port=$4 relayPort=$5 work=$6
frames=120
rm -rf "$work"
mkdir -p "$work"
head -c 32 /dev/urandom >"$work/stream.key"
"$microsnap" live --port "$port" --key-file "$work/stream.key" --idle 5 --queue 1000 --quiet \
  >"$work/live.json" 2>"$work/live.err" &
live=$!
wait_until_listening "$work/live.err" "$live"
"$microsnap" relay --listen "127.0.0.1:$relayPort" --to "127.0.0.1:$port" \
  --link "loss=5%,seed=3" --seconds 60 >"$work/relay.json" 2>"$work/relay.err" &
relay=$!
i=0
until grep -q '^relaying' "$work/relay.err" 2>/dev/null; do
  i=$((i + 1))
  [ $i -lt 300 ] || { echo "the relay did not start"; cat "$work/relay.err"; exit 1; }
  sleep 0.1
done
"$send" --script "$script" --to "127.0.0.1:$relayPort" --key-file "$work/stream.key" \
  --max-frames $frames --speed 2 --quiet
status=0
wait $live || status=$?
kill -INT $relay
wait $relay || true
cat "$work/live.err"
[ "$status" -eq 0 ] || { echo "FAIL: microsnap live exited $status"; exit 1; }
tail -n 1 "$work/live.json" >"$work/summary.json"
# Each check: a jq expression over the summary (the relay's counts as $relay), and what it means.
check() {
  jq -e --slurpfile relay "$work/relay.json" "$1" "$work/summary.json" >/dev/null ||
    { echo "FAIL: $2"; jq -c .receiver "$work/summary.json"; exit 1; }
}
check ".receiver.bye and .receiver.bye_frames_sent == $frames" "the bye came, with $frames frames"
check ".receiver | .frames_complete + ([.frames_dropped[]] | add) + .frames_unseen == $frames" \
  "every frame is complete, dropped by cause, or unseen"
check '.receiver.frames_dropped | .bad_crc == 0 and .inconsistent == 0' "no frame corrupted"
check '.frames == .receiver.frames_complete' "every complete frame mapped (queue 1000)"
check '$relay[0].relay.forward.lost > 0' "the relay lost datagrams"
check '.receiver | .acks_sent >= 1 and .unbound == 0' "the session bound through the relay"
check '.receiver | .reports_sent > 0 and .link_loss > 0' "the reports measured the loss"
check '.receiver | .parity_shards > 0 and .fragments_rebuilt > 0' "parity rebuilt fragments"
jq -r --slurpfile relay "$work/relay.json" '.receiver | "[ figure   ] live through the relay at 5% loss, keyed: \(.frames_complete) of '"$frames"' frames complete, \($relay[0].relay.forward.lost) datagrams lost on the way, \(.fragments_rebuilt) rebuilt from parity, \(.nacks_sent) nacks; gyro \(.gyro_readings) readings, \(.gyro_lost) lost"' "$work/summary.json"
