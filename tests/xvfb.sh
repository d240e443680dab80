#!/bin/sh
# xvfb.sh CMD [ARGS...]: runs CMD with DISPLAY set to a fresh Xvfb server
# (1600x900, 24 bits) and stops the server after it; exits with CMD's status.
# Xvfb picks its own free display number and tells it on a pipe (-displayfd),
# so window tests started at the same moment never race for one, as
# `xvfb-run -a` can (two of them took :99 and one window found no server).
set -eu
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mkfifo "$dir/display"
# -noreset: the server never regenerates (when its last client leaves, it would,
# and a window connecting then finds no server).
Xvfb -displayfd 3 -screen 0 1600x900x24 -nolisten tcp -noreset 3>"$dir/display" 2>"$dir/xvfb.log" &
xvfb=$!
display=""
read -r display <"$dir/display" || :
if [ -z "$display" ]; then
  echo "xvfb.sh: Xvfb did not start:" >&2
  cat "$dir/xvfb.log" >&2
  exit 1
fi
# The server's socket, before the window looks for it (at most 10 s).
tries=0
while [ ! -S "/tmp/.X11-unix/X$display" ] && [ "$tries" -lt 100 ]; do
  sleep 0.1
  tries=$((tries + 1))
done
status=0
DISPLAY=":$display" "$@" || status=$?
if [ "$status" -ne 0 ]; then
  alive=no
  kill -0 "$xvfb" 2>/dev/null && alive=yes
  socket=no
  [ -S "/tmp/.X11-unix/X$display" ] && socket=yes
  echo "xvfb.sh: the command exited $status on display :$display (server running: $alive," \
    "socket: $socket); the server said:" >&2
  cat "$dir/xvfb.log" >&2
fi
kill "$xvfb" 2>/dev/null || :
wait "$xvfb" 2>/dev/null || :
exit $status
