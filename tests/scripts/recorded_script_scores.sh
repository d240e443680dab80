#!/bin/sh
# A headless run recorded with its truth, then replayed and scored against
# that truth: the replay builds the same graph and scores the same (route
# error, closures, loop), and its --expect set passes; a failing set exits 1.
# Usage: recorded_script_scores.sh MICROSNAP ASSETS WORKDIR
set -eu
microsnap=$1 assets=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
"$microsnap" headless "$assets/scripts/pivot.msnap" --quiet --record "$work/rec" > "$work/headless.json"
"$microsnap" replay "$work/rec" --fast --quiet --expect "$assets/scripts/pivot.expect" \
  --same-place 1 > "$work/replay.json"
jq -e --slurpfile h "$work/headless.json" '
  .passed == true and .graph_digest == $h[0].graph_digest and
  .groundtruth.frames_scored == $h[0].frames and
  .groundtruth.false_closures == $h[0].false_closures and
  .groundtruth.loop_closures == $h[0].loop_closures and
  .groundtruth.first_loop_closure_at_deg == $h[0].first_loop_closure_at_deg and
  (.groundtruth.route_error_mean_deg - $h[0].route_error_mean_deg | fabs) < 0.01 and
  (.groundtruth.orientation_error_mean_deg - $h[0].orientation_error_mean_deg | fabs) < 0.01
' "$work/replay.json" > /dev/null || {
  echo "replay's scores differ from headless's:"; cat "$work/replay.json"; exit 1; }
# An expectation the run cannot meet fails the replay, naming it.
printf 'expect route_error below 0.1\n' > "$work/strict.expect"
if "$microsnap" replay "$work/rec" --fast --quiet --expect "$work/strict.expect" > "$work/strict.json"; then
  echo "an unmet expectation passed"; exit 1
fi
jq -e '.passed == false and .expectations[0].passed == false' "$work/strict.json" > /dev/null
# The same run as a TUM RGB-D sequence (rgb.txt, groundtruth.txt: seconds,
# quaternion x y z w; no gyro), its camera given by --camera: scored from vision.
tum="$work/rgbd_dataset_pivot"
mkdir -p "$tum/rgb"
cp "$work/rec/cam0/data/"* "$tum/rgb/"
awk -F, '!/^#/ { printf "%d.%09d rgb/%s\n", $1 / 1e9, $1 % 1000000000, $2 }' \
  "$work/rec/cam0/data.csv" > "$tum/rgb.txt"
awk -F, '!/^#/ { printf "%d.%09d 0 0 0 %s %s %s %s\n", $1 / 1e9, $1 % 1000000000, $6, $7, $8, $5 }' \
  "$work/rec/state_groundtruth_estimate0/data.csv" > "$tum/groundtruth.txt"
"$microsnap" replay "$tum" --fast --quiet --camera "$work/rec/cam0/sensor.yaml" \
  --expect "$(dirname "$0")/pivot-vision.expect" --same-place 1 > "$work/tum.json" || {
  echo "the TUM sequence failed its expectations:"; cat "$work/tum.json"; exit 1; }
jq -e --slurpfile h "$work/headless.json" '
  .passed == true and .gyro_readings == 0 and .groundtruth.frames_scored == $h[0].frames
' "$work/tum.json" > /dev/null || { echo "the TUM replay is not the run:"; cat "$work/tum.json"; exit 1; }
echo "recorded script scored as headless: $(jq -c .groundtruth "$work/replay.json"); as TUM: $(jq -c .groundtruth "$work/tum.json")"
