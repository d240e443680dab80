#!/bin/sh
# The window over a live stream, under Xvfb: microsnap live --ui listens on
# loopback, microsnap-send streams a headless script's virtual camera to it,
# and the window clicks the graph at a bearing, lets the route update, takes a
# screenshot and closes.  As in ui_screenshot.sh, the exported state must show
# the clicked node as the target with a reachable route drawn, and the PNG
# must be the window's size and not blank.
#   ui_live.sh MICROSNAP MICROSNAP_SEND PNG_CHECK SCRIPT PORT WORKDIR
#
# --after-frames counts frames processed (not the window's own frames, nor
# the snapshots a click re-routes): until the first frame arrives there is no
# snapshot and nothing is counted.  So the window clicks at frame 60 and
# shoots at 120 (and 30 after the click) however late the sender starts.
# On tests/scripts/live-pivot.msnap (start at azimuth 20, turning towards
# higher azimuths at 60 deg/s, 164 frames at 24 fps) the view is at ~150 at
# the click and ~-60 at the screenshot, and the loop closes at ~frame 130.
# The bearing 90,-10 is mapped by frame ~35 and stays out of view from the
# click to frame ~155, so the route to it has hops even when a busy machine
# shoots some frames late.
set -eu
microsnap=$1 send=$2 check=$3 script=$4 port=$5 work=$6
limit=120  # seconds for the whole run; it takes ~10
rm -rf "$work"
mkdir -p "$work"

live="" sender=""
# On the way out, whatever is left.  timeout(1) leads its own process group
# (xvfb.sh, Xvfb, the window).  The window ignores SIGTERM but ends when its
# X server does, and xvfb.sh then tidies up (its temporary folder); the
# whole group is killed only if that does not do.
stop() {
  [ -z "$sender" ] || kill -TERM "$sender" 2>/dev/null || :
  if [ -n "$live" ] && kill -0 "$live" 2>/dev/null; then
    xvfb=$(pgrep -g "$live" -x Xvfb || :)
    if [ -n "$xvfb" ]; then
      kill -TERM $xvfb 2>/dev/null || :
    else
      kill -TERM "-$live" 2>/dev/null || kill -TERM "$live" 2>/dev/null || :
    fi
    i=0
    while kill -0 "-$live" 2>/dev/null && [ $i -lt 50 ]; do
      i=$((i + 1))
      sleep 0.1
    done
    kill -KILL "-$live" 2>/dev/null || :
  fi
}
trap stop EXIT
trap 'exit 1' INT TERM HUP
fail() {
  echo "FAIL: $1"
  cat "$work/live.err" "$work/send.out" 2>/dev/null || :
  exit 1
}

deadline=$(($(date +%s) + limit))
timeout -k 10 $((limit + 30)) sh "$(dirname "$0")/xvfb.sh" \
  "$microsnap" live --ui --port "$port" --screenshot "$work/window.png" --after-frames 120 \
  --click-bearing 90,-10 --state "$work/state.json" >"$work/live.json" 2>"$work/live.err" &
live=$!
until grep -q '^listening' "$work/live.err" 2>/dev/null; do  # Xvfb is up, the socket bound
  kill -0 "$live" 2>/dev/null || fail "microsnap live --ui did not start"
  [ "$(date +%s)" -lt "$deadline" ] || fail "microsnap live --ui did not start in $limit s"
  sleep 0.1
done
timeout $((limit + 30)) "$send" --script "$script" --to "127.0.0.1:$port" \
  >"$work/send.out" 2>&1 &
sender=$!

# The window closes itself after the screenshot (or at the sender's bye).  A
# sender that fails leaves it waiting for frames: that ends the test at once.
send_status=""
while kill -0 "$live" 2>/dev/null; do
  if [ -z "$send_status" ] && ! kill -0 "$sender" 2>/dev/null; then
    send_status=0
    wait "$sender" || send_status=$?
    sender=""
    [ "$send_status" -eq 0 ] || fail "microsnap-send exited with $send_status"
  fi
  [ "$(date +%s)" -lt "$deadline" ] || fail "microsnap live --ui did not close in $limit s"
  sleep 0.2
done
live_status=0
wait "$live" || live_status=$?
live=""
if [ -z "$send_status" ]; then  # it streams on into the closed port, then ends
  send_status=0
  wait "$sender" || send_status=$?
  sender=""
fi

cat "$work/live.err" "$work/send.out"
tail -n 1 "$work/live.json"  # the summary: the receiver's counts
status=0
[ "$live_status" -eq 0 ] || { echo "FAIL: microsnap live --ui exited with $live_status"; status=1; }
[ "$send_status" -eq 0 ] || { echo "FAIL: microsnap-send exited with $send_status"; status=1; }
[ -s "$work/state.json" ] || { echo "FAIL: the window wrote no state"; exit 1; }
. "$(dirname "$0")/ui_checks.sh"
check_window "$work/state.json" "$work/window.png" "$check" || status=1
exit $status
