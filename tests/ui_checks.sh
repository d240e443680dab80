# Sourced by the window's tests.  The state JSON the window writes with its
# screenshot (--state) holds the numbers of the snapshot on show and what the
# panels drew for them; these hold the one to the other.

# field NAME: the value of the first "NAME": in $state (a number, true, false).
field() { grep -o "\"$1\": [^,}]*" "$state" | head -n 1 | sed 's/.*: //'; }
# text NAME: the string value of "NAME", without its quotes.
text() { grep -o "\"$1\": \"[^\"]*\"" "$state" | head -n 1 | sed 's/^[^:]*: "//; s/"$//'; }
# pair NAME: the two numbers of "NAME": [a, b], as "a b" (empty when null).
pair() { grep -o "\"$1\": \[[^]]*\]" "$state" | head -n 1 | sed 's/.*\[//; s/\]//; s/,//'; }

# check_window STATE.json PNG PNG_CHECK prints the state and returns 1 unless
# the clicked node is the target with a reachable route of at least one hop
# drawn, the Route panel's words and arrow agree with the route's numbers
# (and with a script's truth), the Graph panel drew what the state says it
# shows, and the PNG is the window's size (1600x900) and not blank.
check_window() {
  state=$1 png=$2 png_check=$3
  cat "$state"
  ok=0
  clicked=$(field clicked_node)
  [ "$clicked" -ge 0 ] || { echo "FAIL: the click picked no node"; ok=1; }
  [ "$(field target)" = "$clicked" ] || { echo "FAIL: target is not the clicked node"; ok=1; }
  [ "$(field route_reachable)" = true ] || { echo "FAIL: no route to the target"; ok=1; }
  [ "$(field route_drawn)" = true ] || { echo "FAIL: the route was not drawn"; ok=1; }
  [ "$(field route_hops)" -ge 1 ] || { echo "FAIL: a route of no hops"; ok=1; }
  check_route_words "$state" || ok=1
  check_graph_drawn "$state" || ok=1
  "$png_check" "$png" 1600 900 || { echo "FAIL: screenshot"; ok=1; }
  return $ok
}

# check_route_words STATE.json: the words the Route panel shows ("turn left
# 74.9 deg, up 0.3 deg"), the arrow it draws (a unit vector on screen, +x
# right, +y down) and the route's rotation (positive yaw: right, positive
# pitch: up) agree; with a script's truth, the route's rotation is the true
# one (from the true view axis to the target's true bearing, on the route's
# branch: before the loop closes it goes the long way round) within 8 deg,
# and the words turn the way the truth does.
check_route_words() {
  state=$1
  words=$(text route_text)
  [ -n "$words" ] || { echo "FAIL: the Route panel shows no words for a reachable route"; return 1; }
  arrow=$(pair route_arrow)
  true_view=$(pair true_view_deg)
  true_target=$(pair true_target_deg)
  awk -v yaw="$(field route_dyaw_deg)" -v pitch="$(field route_dpitch_deg)" \
      -v turn="$(text route_turn)" -v tilt="$(text route_tilt)" -v words="$words" \
      -v arrow="$arrow" -v true_view="$true_view" -v true_target="$true_target" '
    function abs(x) { return x < 0 ? -x : x }
    function round(x) { return x < 0 ? -int(-x + 0.5) : int(x + 0.5) }
    function fail(why) { print "FAIL: " why; bad = 1 }
    BEGIN {
      want_turn = yaw >= 0 ? "right" : "left"
      want_tilt = pitch >= 0 ? "up" : "down"
      if (turn != want_turn) fail("route_dyaw_deg " yaw " is a turn " want_turn ", the panel says " turn)
      if (tilt != want_tilt) fail("route_dpitch_deg " pitch " is " want_tilt ", the panel says " tilt)
      # "turn left 74.9 deg, up 0.3 deg": the words and their numbers.
      n = split(words, w, /[ ,]+/)
      if (n != 7 || w[1] != "turn" || w[2] != turn || w[4] != "deg" || w[5] != tilt || w[7] != "deg")
        fail("the words \"" words "\" do not say turn " turn ", " tilt)
      if (abs(w[3] - abs(yaw)) > 0.05 + 1e-6) fail("the words say " w[3] " deg of yaw, the route " yaw)
      if (abs(w[6] - abs(pitch)) > 0.05 + 1e-6) fail("the words say " w[6] " deg of pitch, the route " pitch)
      # The arrow: along (yaw, -pitch) on screen, unit length.
      split(arrow, a, " ")
      len = sqrt(yaw * yaw + pitch * pitch)
      if (abs(a[1] - yaw / len) > 1e-3 || abs(a[2] + pitch / len) > 1e-3)
        fail("the arrow (" a[1] ", " a[2] ") does not point along yaw " yaw ", pitch " pitch)
      if (true_view != "" && true_target != "") {
        split(true_view, v, " ")
        split(true_target, t, " ")
        d = t[1] - v[1]
        d = d - 360 * round(d / 360)                # the short way, [-180, 180]
        true_yaw = d + 360 * round((yaw - d) / 360)  # on the branch the route is on
        true_pitch = t[2] - v[2]
        printf "route yaw %.2f pitch %.2f deg; true %.2f, %.2f deg; the panel: %s\n", \
               yaw, pitch, true_yaw, true_pitch, words
        if (abs(yaw - true_yaw) > 8) fail("the route turns " yaw " deg, the truth " true_yaw)
        if (abs(pitch - true_pitch) > 8) fail("the route tilts " pitch " deg, the truth " true_pitch)
        if ((true_yaw >= 0 ? "right" : "left") != turn) fail("the truth turns the other way: " true_yaw)
      }
      exit bad
    }' || return 1
}

# check_graph_drawn STATE.json: every route segment drawn (a canvas that
# shows -180 to 180 shows a segment across the seam at both edges), every
# node the view observes highlighted, the view's outline drawn, the seam
# labelled -180 on the canvas's left edge and 180 on its right, and the
# route-length plot's scale above the route's length.
check_graph_drawn() {
  state=$1
  awk -v span="$(pair graph_span_deg)" -v hops="$(field route_hops)" \
      -v drawn="$(field route_segments_drawn)" -v across="$(field route_segments_across_seam)" \
      -v in_view="$(field in_view_nodes)" -v highlighted="$(field in_view_highlighted)" \
      -v outlines="$(field outline_copies_drawn)" -v plot="$(pair route_plot_range_deg)" \
      -v route_length="$(field route_length_deg)" \
      -v labels="$(grep -o '"azimuth_labels": \[[^]]*\]' "$state" | sed 's/.*\[//; s/\]//; s/[",]//g')" '
    function fail(why) { print "FAIL: " why; bad = 1 }
    BEGIN {
      split(span, s, " ")
      want = hops + (s[1] <= -180 && s[2] >= 180 ? across : 0)
      if (drawn < want) fail(drawn " route segments drawn for " hops " hops, " across " across the seam")
      if (highlighted < in_view) fail(highlighted " of the " in_view " nodes in view highlighted")
      if (outlines < 1) fail("the view outline was not drawn")
      n = split(labels, l, " ")
      # Then the first and last grid lines (every 30 deg) are at the seam.
      if (s[1] <= -180 && s[1] > -210 && l[1] != "-180") fail("the left seam reads " l[1] ", not -180")
      if (s[2] >= 180 && s[2] < 210 && l[n] != "180") fail("the right seam reads " l[n] ", not 180")
      split(plot, p, " ")
      if (p[1] != 0 || p[2] < route_length) fail("the plot range " p[1] ".." p[2] " deg misses " route_length)
      exit bad
    }' || return 1
}
