#!/bin/sh
# A camera without a gyroscope, as an image folder and as a video file, into
# microsnap live: the frames of a 105-degree pivot (pivot-frames.msnap,
# recorded by headless --record) are sent by microsnap-send --images and, made
# into a Motion-JPEG AVI, by --video.  Vision alone gives the orientation, and
# at the end the route to the target near the start (bearing 5, 0) turns left
# by about 100 degrees (measured: 106.4; the target is the node nearest that
# bearing).  Loopback may lose a datagram on a busy machine: every frame the
# receiver completed must be mapped, and most must arrive.
#   live_no_gyro.sh MICROSNAP MICROSNAP_SEND MAKE_VIDEO SCRIPT PORT WORKDIR
set -eu
. "$(dirname "$0")/live_listening.sh"
microsnap=$1 send=$2 make_video=$3 script=$4 port=$5 work=$6
rm -rf "$work"
mkdir -p "$work"
"$microsnap" headless "$script" --quiet --record "$work/rec" >"$work/headless.json"
frames_dir="$work/rec/cam0/data"
"$make_video" "$frames_dir" "$work/pivot.avi" 24
status=0
for source in images video; do
  out="$work/$source"
  "$microsnap" live --port "$port" --queue 200 --idle 20 --target 5,0 >"$out.json" 2>"$out.err" &
  live=$!
  wait_until_listening "$out.err" "$live"
  if [ "$source" = images ]; then
    "$send" --images "$frames_dir" --fps 24 --hfov 60 --to "127.0.0.1:$port" --quiet
  else
    "$send" --video "$work/pivot.avi" --hfov 60 --to "127.0.0.1:$port" --quiet
  fi
  live_status=0
  wait $live || live_status=$?
  summary=$(tail -n 1 "$out.json")
  last=$(grep '^{"frame"' "$out.json" | tail -n 1)
  field() { echo "$1" | grep -o "\"$2\": [^,}]*" | head -n 1 | sed 's/.*: //'; }
  frames=$(field "$summary" frames) complete=$(field "$summary" frames_complete)
  yaw=$(echo "$last" | grep -o '"net_yaw_deg": [^,}]*' | sed 's/.*: //')
  echo "$source: $frames frames mapped of $complete received; route yaw at the end ${yaw:-none}"
  [ "$live_status" -eq 0 ] || { echo "FAIL ($source): microsnap live exited $live_status"; cat "$out.err"; status=1; }
  [ "${frames:-0}" -ge 70 ] || { echo "FAIL ($source): only ${frames:-0} of 97 frames mapped"; status=1; }
  [ "${frames:-0}" = "${complete:-x}" ] || { echo "FAIL ($source): $complete received, $frames mapped"; status=1; }
  grep -q "has no gyroscope" "$out.err" || { echo "FAIL ($source): no-gyro warning missing"; status=1; }
  awk -v y="${yaw:-nan}" 'BEGIN { exit !(y >= -112 && y <= -96) }' ||
    { echo "FAIL ($source): the route turns ${yaw:-nowhere} deg, not left by about 100 to 106"; status=1; }
done
[ "$status" -eq 0 ] && echo "an image folder and a video file route without a gyro"
exit $status
