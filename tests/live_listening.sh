# Sourced by the live tests: waits until `microsnap live`, started in the
# background, says on its stderr (file $1) that its socket is bound. A hang
# guard, not a time limit: 60 s, then the test fails showing what live said.
wait_until_listening() {
  i=0
  until grep -q '^listening' "$1" 2>/dev/null; do
    i=$((i + 1))
    [ $i -lt 600 ] || { echo "microsnap live did not start"; cat "$1"; exit 1; }
    sleep 0.1
  done
}
