#!/bin/sh
# The window as a user sees it, under Xvfb: start it on the bundled pivot,
# click the graph at a bearing, let the route update, take a screenshot.  The
# app's exported state must show the clicked node as the target with a
# reachable route drawn, the Route panel's words and arrow must agree with
# the route and with the script's truth (ui_checks.sh), and the PNG must be
# the window's size and not blank.  It clicks 60,-5 at frame 60 and shoots at
# frame 120: on the pivot (30 deg/s from 0.5 s) the view is then near 135
# deg and the route a LEFT turn of about 75 deg.
#   ui_screenshot.sh MICROSNAP PNG_CHECK SCRIPT WORKDIR
set -eu
microsnap=$1 check=$2 script=$3 work=$4
rm -rf "$work"
mkdir -p "$work"
xvfb-run -a -s "-screen 0 1600x900x24" \
  "$microsnap" headless "$script" --ui --screenshot "$work/window.png" --after-frames 120 \
  --click-bearing 60,-5 --state "$work/state.json"
. "$(dirname "$0")/ui_checks.sh"
check_window "$work/state.json" "$work/window.png" "$check"
