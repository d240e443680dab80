#!/bin/sh
# The live mode end to end, as a user runs it: microsnap-send streams a
# headless script's virtual camera over UDP on loopback to microsnap live,
# which maps it and records it; the recording is then replayed.  Loopback may
# lose datagrams on a busy machine, so what is checked is what holds under
# loss: the recording holds every frame live mapped, and its replay builds
# live's graph (equal digests).  Only when nothing was lost must live also
# build the headless graph (the in-process LivePipeline test checks that
# loss-free by construction).
#   live_roundtrip.sh MICROSNAP MICROSNAP_SEND SCRIPT PORT WORKDIR
set -eu
. "$(dirname "$0")/live_listening.sh"
microsnap=$1 send=$2 script=$3 port=$4 work=$5
rm -rf "$work"
mkdir -p "$work"
opts="--params-from $script --target-node 3"

"$microsnap" live --port "$port" --queue 1000 --record "$work/rec" --idle 20 $opts --quiet \
  >"$work/live.json" 2>"$work/live.err" &
live=$!
wait_until_listening "$work/live.err" "$live"  # the socket is bound
"$send" --script "$script" --to "127.0.0.1:$port" --speed 2 --quiet
live_status=0
wait $live || live_status=$?
"$microsnap" headless "$script" --quiet >"$work/headless.json"
"$microsnap" replay "$work/rec" --fast $opts --quiet --no-progress >"$work/replay.json"

field() { grep -o "\"$1\": [^,}]*" "$2" | head -1 | sed 's/.*: //; s/"//g'; }
live_digest=$(field graph_digest "$work/live.json")
replay_digest=$(field graph_digest "$work/replay.json")
headless_digest=$(field graph_digest "$work/headless.json")
live_frames=$(field frames "$work/live.json")
replay_frames=$(field frames "$work/replay.json")
recorded=$(grep -o '"recording": {[^}]*' "$work/live.json" | grep -o '"frames": [0-9]*' | sed 's/.*: //')
lost=$(($(field frames_unseen "$work/live.json") + $(field frames_queue_dropped "$work/live.json")))
for n in $(grep -o '"frames_dropped": {[^}]*' "$work/live.json" | grep -o '[0-9][0-9]*'); do
  lost=$((lost + n))
done
echo "[ figure   ] live round trip: $live_frames frames live, $recorded recorded, $replay_frames replayed, lost $lost; digests live $live_digest replay $replay_digest headless $headless_digest"
cat "$work/live.err"
status=0
[ "$live_status" -eq 0 ] || { echo "FAIL: microsnap live exited $live_status"; status=1; }
[ "${live_frames:-0}" -gt 0 ] || { echo "FAIL: live mapped no frame"; status=1; }
[ "$recorded" = "$live_frames" ] || { echo "FAIL: recorded $recorded of $live_frames frames"; status=1; }
[ "$replay_frames" = "$live_frames" ] || { echo "FAIL: replayed $replay_frames of $live_frames"; status=1; }
[ "$replay_digest" = "$live_digest" ] || { echo "FAIL: replayed graph differs from live"; status=1; }
if [ "$lost" -eq 0 ]; then
  [ "$live_digest" = "$headless_digest" ] || { echo "FAIL: nothing lost, yet live's graph differs from headless"; status=1; }
else
  echo "note: loopback lost $lost frames on this run; live's graph is compared with its own recording's replay only"
fi
exit $status
