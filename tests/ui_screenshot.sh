#!/bin/sh
# The window as a user sees it, under Xvfb: start it on the bundled pivot,
# click the graph at a bearing, let the route update, take a screenshot.  The
# app's exported state must show the clicked node as the target with a
# reachable route drawn, the Route panel's words and arrow must agree with
# the route and with the script's truth (ui_checks.sh), and the PNG must be
# the window's size and not blank.
#   ui_screenshot.sh MICROSNAP PNG_CHECK SCRIPT WORKDIR [AFTER_FRAMES AZ,EL [seam]]
# By default it clicks 60,-5 at frame 60 and shoots at frame 120: on the
# pivot (30 deg/s from 0.5 s) the view is then near 135 deg and the route a
# LEFT turn of about 75 deg.  With "seam" the route must cross +-180: the
# pivot with 200 150,-5 clicks a node near 140 deg at frame 100 and shoots
# with the view past 230 deg, before the loop closes (~380 deg), so the route
# goes back left over the seam however late a busy machine clicks or shoots.
set -eu
microsnap=$1 check=$2 script=$3 work=$4
after=${5:-120} bearing=${6:-60,-5} seam=${7:-}
rm -rf "$work"
mkdir -p "$work"
sh "$(dirname "$0")/xvfb.sh" \
  "$microsnap" headless "$script" --ui --screenshot "$work/window.png" --after-frames "$after" \
  --click-bearing "$bearing" --state "$work/state.json"
. "$(dirname "$0")/ui_checks.sh"
status=0
check_window "$work/state.json" "$work/window.png" "$check" || status=1
if [ -n "$seam" ]; then
  state=$work/state.json
  [ "$(field route_segments_across_seam)" -ge 1 ] || { echo "FAIL: the route does not cross the seam"; status=1; }
fi
exit $status
