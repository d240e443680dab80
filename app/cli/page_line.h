// What the web sender page is told after each frame: from the frame's JSON
// line, the route to the target and the words and arrow of the Route panel
// (ui/route_guidance.h), so the phone's screen says what the window says.
#pragma once

#include <optional>
#include <string>

namespace microsnap::app {

// {"frame": N, "t": S, "nodes": N, "route": {...the line's...} | null,
//  "guidance": {"text": "turn left 74.9 deg, up 0.3 deg", "arrow_x": X,
//  "arrow_y": Y} | null}; nullopt for a line that is not a frame's.
std::optional<std::string> pageLine(const std::string& frameLine);

}  // namespace microsnap::app
