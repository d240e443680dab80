#!/bin/sh
# `microsnap` without a command, given the window's options, under Xvfb: the
# window opens on the bundled pivot and takes them (click, screenshot, state)
# as `microsnap headless SCRIPT --ui` does.  The state and PNG are checked as
# in ui_screenshot.sh.  At frame 36 the view is near 28 deg, so 30,-5 is
# mapped; at frame 72 it is near 75 deg and the node left of the view.
#   ui_no_command.sh MICROSNAP PNG_CHECK WORKDIR
set -eu
microsnap=$1 check=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
sh "$(dirname "$0")/xvfb.sh" \
  "$microsnap" --screenshot "$work/window.png" --after-frames 72 --click-bearing 30,-5 \
  --state "$work/state.json"
. "$(dirname "$0")/ui_checks.sh"
check_window "$work/state.json" "$work/window.png" "$check"
