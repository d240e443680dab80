#!/bin/sh
# The window as a user sees it, under Xvfb: start it on the bundled pivot,
# click the graph at a bearing, let the route update, take a screenshot.  The
# app's exported state must show the clicked node as the target with a
# reachable route drawn, and the PNG must be the window's size and not blank.
#   ui_screenshot.sh MICROSNAP PNG_CHECK SCRIPT WORKDIR
set -eu
microsnap=$1 check=$2 script=$3 work=$4
rm -rf "$work"
mkdir -p "$work"
xvfb-run -a -s "-screen 0 1600x900x24" \
  "$microsnap" headless "$script" --ui --screenshot "$work/window.png" --after-frames 120 \
  --click-bearing 60,-5 --state "$work/state.json"
cat "$work/state.json"
status=0
field() { grep -o "\"$1\": [^,}]*" "$work/state.json" | sed 's/.*: //'; }
clicked=$(field clicked_node)
[ "$clicked" -ge 0 ] || { echo "FAIL: the click picked no node"; status=1; }
[ "$(field target)" = "$clicked" ] || { echo "FAIL: target is not the clicked node"; status=1; }
[ "$(field route_reachable)" = true ] || { echo "FAIL: no route to the target"; status=1; }
[ "$(field route_drawn)" = true ] || { echo "FAIL: the route was not drawn"; status=1; }
[ "$(field route_hops)" -ge 1 ] || { echo "FAIL: a route of no hops"; status=1; }
"$check" "$work/window.png" 1600 900 || { echo "FAIL: screenshot"; status=1; }
exit $status
