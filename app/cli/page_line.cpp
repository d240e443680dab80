#include "app/cli/page_line.h"

#include <nlohmann/json.hpp>

#include "ui/route_guidance.h"

namespace microsnap::app {

std::optional<std::string> pageLine(const std::string& frameLine) try {
  const nlohmann::json line = nlohmann::json::parse(frameLine, nullptr, false);
  if (!line.is_object() || !line.contains("frame")) return std::nullopt;
  nlohmann::json out = {{"frame", line["frame"]},
                        {"t", line.value("t", 0.0)},
                        {"nodes", line.value("nodes", 0)},
                        {"route", line.value("route", nlohmann::json())},
                        {"guidance", nullptr}};
  const nlohmann::json& route = out["route"];
  if (route.is_object() && route.value("reachable", false)) {
    const ui::RouteGuidance g =
        ui::routeGuidance(route.value("net_yaw_deg", 0.0), route.value("net_pitch_deg", 0.0));
    out["guidance"] = {{"text", g.text}, {"arrow_x", g.arrowX}, {"arrow_y", g.arrowY}};
  }
  return out.dump();
} catch (const nlohmann::json::exception&) {
  return std::nullopt;  // a field of another type than a frame line's
}

}  // namespace microsnap::app
