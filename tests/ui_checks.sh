# Sourced by the window's tests: check_window STATE.json PNG PNG_CHECK prints
# the state and returns 1 unless the clicked node is the target with a
# reachable route of at least one hop drawn, and the PNG is the window's
# size (1600x900) and not blank.
check_window() {
  state=$1 png=$2 png_check=$3
  cat "$state"
  ok=0
  field() { grep -o "\"$1\": [^,}]*" "$state" | sed 's/.*: //'; }
  clicked=$(field clicked_node)
  [ "$clicked" -ge 0 ] || { echo "FAIL: the click picked no node"; ok=1; }
  [ "$(field target)" = "$clicked" ] || { echo "FAIL: target is not the clicked node"; ok=1; }
  [ "$(field route_reachable)" = true ] || { echo "FAIL: no route to the target"; ok=1; }
  [ "$(field route_drawn)" = true ] || { echo "FAIL: the route was not drawn"; ok=1; }
  [ "$(field route_hops)" -ge 1 ] || { echo "FAIL: a route of no hops"; ok=1; }
  "$png_check" "$png" 1600 900 || { echo "FAIL: screenshot"; ok=1; }
  return $ok
}
