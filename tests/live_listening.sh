# Sourced by the live tests: waits until `microsnap live`, started in the
# background, says on its stderr (file $1) that its socket is bound; fails at
# once if its process ($2, when given) has ended. A hang guard, not a time
# limit: 30 s, then the test fails showing what live said.
wait_until_listening() {
  i=0
  until grep -q '^listening' "$1" 2>/dev/null; do
    i=$((i + 1))
    if [ -n "${2:-}" ] && ! kill -0 "$2" 2>/dev/null; then
      echo "microsnap live ended before listening"
      cat "$1"
      exit 1
    fi
    [ $i -lt 300 ] || { echo "microsnap live did not start in 30 s"; cat "$1"; exit 1; }
    sleep 0.1
  done
}
