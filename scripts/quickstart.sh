#!/usr/bin/env bash
# microsnap quick start on Debian 12.
#   scripts/quickstart.sh run    install what is missing, build (Release), run the demo
#   scripts/quickstart.sh test   install what is missing, build, run the whole test suite
#                                (Release with warnings as errors, then ASan + UBSan)
# Packages are installed with apt-get as root, or through sudo otherwise.
set -euo pipefail

mode=${1:-}
case "$mode" in
  run | test) ;;
  *)
    echo "usage: $0 run|test" >&2
    exit 2
    ;;
esac

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=$(nproc 2>/dev/null || echo 2)

packages=(g++ cmake make pkg-config libopencv-dev liblemon-dev libeigen3-dev libgtest-dev
  libbenchmark-dev libboost-dev libssl-dev libimgui-dev libglfw3-dev libgl-dev libgl1-mesa-dri
  libturbojpeg0-dev libsqlite3-dev nlohmann-json3-dev libyaml-cpp-dev libcli11-dev libisal-dev
  libopengv-dev xvfb xauth)
# The test command: libFuzzer for a short fuzz, jq for the shell tests' JSON,
# chromium for the web sender's test in a real browser (with Node.js, unless
# one is installed already).
test_packages=(clang libclang-rt-14-dev jq chromium)
command -v node >/dev/null 2>&1 || test_packages+=(nodejs npm)

install_missing() {
  local missing=()
  [ "$mode" = test ] && packages+=("${test_packages[@]}")
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "== installing Debian packages: ${missing[*]}"
  local sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
}

build() {  # build DIR [cmake options...]
  local dir=$1
  shift
  cmake -S "$root" -B "$dir" "$@"
  cmake --build "$dir" -j "$jobs"
}

install_missing

# The browser test's Node.js packages (puppeteer-core), as tests/web/package-lock.json pins them.
install_node_packages() {
  local web="$root/tests/web"
  if [ ! -d "$web/node_modules/puppeteer-core" ] || [ "$web/package-lock.json" -nt "$web/node_modules" ]; then
    echo "== installing the browser test's npm packages into tests/web/node_modules"
    npm ci --prefix "$web" --no-audit --no-fund --loglevel=error
  fi
}

if [ "$mode" = run ]; then
  build "$root/build" -DCMAKE_BUILD_TYPE=Release
  exec "$root/build/app/microsnap"  # the window when there is a display, else the told demo
fi

start=$(date +%s)
elapsed() { echo "$(($(date +%s) - start)) s"; }

install_node_packages
echo "== Release build, warnings as errors"
build "$root/build" -DCMAKE_BUILD_TYPE=Release -DMICROSNAP_WERROR=ON
# One run, verbose into a log: failures are shown, and the figures the tests
# print (and the headless scripts' summaries) are taken from the same run.
log="$root/build/ctest-verbose.log"
if ! ctest --test-dir "$root/build" --output-on-failure -V -j "$jobs" >"$log" 2>&1; then
  grep -E 'Failed|FAILED|Error|error:' "$log" | tail -60
  grep -A3 '% tests passed' "$log"
  echo "see $log"
  exit 1
fi
grep -E '% tests passed|Total Test time' "$log"
echo "== figures measured by the tests ($(elapsed))"
grep -o '\[ figure   \].*' "$log" | sort -u || true
grep -o '{"summary": true, "script": .*' "$log" |  # errors, switch angle, closures
  sed 's/^/[ figure   ] /' || true

echo "== AddressSanitizer + UBSan build, Clang ($(elapsed))"
# Clang: the same sanitizers, and its warnings with -Werror beside GCC's in the
# Release build above; it builds this tree in 3.4 minutes on 2 cores where GCC
# takes 5.2, and the sanitized tests run as fast. -O1 -g1: the optimisation
# AddressSanitizer's documentation recommends, and line tables (what a
# sanitizer's stack trace needs) instead of full debug information.
# The fuzz targets are built in this tree too (one Clang build instead of two).
# Only the parsing libraries get libFuzzer's coverage instrumentation besides
# the sanitizers (tests/fuzz/CMakeLists.txt); features/ and graph/, where the
# sanitized tests spend their time, do not, which halves that time.
CXX=clang++ build "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMICROSNAP_WERROR=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DMICROSNAP_SANITIZE=ON -DMICROSNAP_BUILD_BENCHMARKS=OFF -DMICROSNAP_BUILD_FUZZERS=ON
echo "== the tests under the sanitizers ($(elapsed))"
# The long headless experiments (and the benches that run them, the kidnaps
# among them, and the pipelines compared with routeTree and weighting on and
# off) and the multi-process live round trip run the same code as the
# in-process live, stream, session and place tests (which do run here); under
# the sanitizers they would cost minutes and find nothing new.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir "$root/build-asan" --output-on-failure -j "$jobs" \
  -E '^(headless\.(pivot|handheld|aliased|aliased-guard-only|featureless_gap|pivot-vision|handheld-vision|gyro-calibration|gyro-calibration-roll|pivot-roll|translation|clock_offset|kidnap|two-rooms|two-rooms-unnoticed|kidnap_to_an_unmapped_view_stays_lost|second_session_on_a_saved_map)|bench\.(aliasing_unseen_panorama|relocalize_kidnaps_on_the_pivot)|ClockOffsetPipeline|RouteTreePipeline|WeightingPipeline|PlacesPipeline|replay\.recorded_script_scored_like_headless|live\.send_live_record_replay_match_headless)$'


echo "== libFuzzer: 5 s per target from the seed corpus (tests/fuzz/), $jobs at a time ($(elapsed))"
# fuzz NAME CORPUS: one target for 5 s on its own core; its figures, or its
# report and the exit status of the failure.
fuzz() {
  local name=$1 corpus=$2 work status=0
  work=$(mktemp -d)  # new inputs go here; the seed corpus stays as committed
  "$root/build-asan/tests/fuzz/$name" -max_total_time=5 -timeout=10 -print_final_stats=1 \
    -artifact_prefix="$work/" "$work" \
    "$root/tests/fuzz/corpus/$corpus" >"$work.log" 2>&1 || status=$?
  grep -E '^stat::(number_of_executed_units|new_units_added)' "$work.log" |
    sed "s/^/[ figure   ] $name: /" || true
  if [ $status -ne 0 ]; then
    tail -40 "$work.log"
    echo "$name failed (exit $status): a crash or a sanitizer report, above (input kept in $work)"
    return $status
  fi
  rm -rf "$work" "$work.log"
}
targets=(fuzz_datagram:datagram fuzz_stream:stream fuzz_recording_csv:recording_csv
  fuzz_stream_items:stream_items fuzz_replay:replay)
fuzz_out=$(mktemp -d)
fuzz_failed=0
for ((i = 0; i < ${#targets[@]}; i += jobs)); do
  pids=()
  for target in "${targets[@]:i:jobs}"; do
    name=${target%%:*}
    fuzz "$name" "${target##*:}" >"$fuzz_out/$name" 2>&1 &
    pids+=($!)
  done
  for pid in "${pids[@]}"; do wait "$pid" || fuzz_failed=1; done
done
for target in "${targets[@]}"; do cat "$fuzz_out/${target%%:*}"; done
rm -rf "$fuzz_out"
[ $fuzz_failed -eq 0 ] || exit 1
echo "== done ($(elapsed))"
