// What the web sender page is told after each frame (app/cli/page_line.h):
// the frame line's route and the Route panel's words and arrow for it.
#include "app/cli/page_line.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ui/route_guidance.h"

namespace microsnap::app::page_line_test {

using nlohmann::json;

json parsedPageLine(const json& frameLine) {
  const std::optional<std::string> line = pageLine(frameLine.dump());
  if (!line) return json();
  return json::parse(*line);  // throws (fails the test) on anything but JSON
}

json frameLine(const json& route) {
  return {{"frame", 12}, {"t", 0.4}, {"nodes", 5}, {"route", route}, {"other", "not passed on"}};
}

TEST(PageLine, ReachableRouteGivesTheRoutePanelsGuidance) {
  for (const auto& [yaw, pitch] :
       {std::pair{-74.9, 0.3}, std::pair{30.0, -12.5}, std::pair{0.0, 0.0}}) {
    const json route = {{"reachable", true}, {"net_yaw_deg", yaw}, {"net_pitch_deg", pitch}};
    const json out = parsedPageLine(frameLine(route));
    ASSERT_TRUE(out.is_object()) << yaw << " " << pitch;
    const ui::RouteGuidance g = ui::routeGuidance(yaw, pitch);
    ASSERT_TRUE(out["guidance"].is_object()) << out.dump();
    EXPECT_EQ(out["guidance"]["text"], g.text);
    EXPECT_FLOAT_EQ(out["guidance"]["arrow_x"].get<float>(), g.arrowX);
    EXPECT_FLOAT_EQ(out["guidance"]["arrow_y"].get<float>(), g.arrowY);
    EXPECT_EQ(out["route"], route);
  }
}

TEST(PageLine, GuidanceSaysLeftForANegativeYaw) {
  const json out = parsedPageLine(
      frameLine({{"reachable", true}, {"net_yaw_deg", -74.9}, {"net_pitch_deg", 0.3}}));
  EXPECT_EQ(out["guidance"]["text"], "turn left 74.9 deg, up 0.3 deg");
  EXPECT_LT(out["guidance"]["arrow_x"].get<double>(), 0);
  EXPECT_LT(out["guidance"]["arrow_y"].get<double>(), 0);  // up is -y on screen
}

TEST(PageLine, FrameFieldsAreCopiedAndNothingElse) {
  const json out = parsedPageLine(frameLine(nullptr));
  EXPECT_EQ(out["frame"], 12);
  EXPECT_DOUBLE_EQ(out["t"].get<double>(), 0.4);
  EXPECT_EQ(out["nodes"], 5);
  EXPECT_FALSE(out.contains("other"));
}

TEST(PageLine, UnreachableOrMissingRouteGivesNullGuidance) {
  const std::vector<json> lines = {
      frameLine({{"reachable", false}, {"net_yaw_deg", 10.0}, {"net_pitch_deg", 2.0}}),
      frameLine({{"net_yaw_deg", 10.0}, {"net_pitch_deg", 2.0}}),
      frameLine(nullptr),
      json{{"frame", 3}},
  };
  for (const json& line : lines) {
    const json out = parsedPageLine(line);
    ASSERT_TRUE(out.is_object()) << line.dump();
    ASSERT_TRUE(out.contains("guidance")) << out.dump();
    EXPECT_TRUE(out["guidance"].is_null()) << out.dump();
    EXPECT_EQ(out["frame"], line["frame"]);
  }
}

TEST(PageLine, LineThatIsNotAFramesGivesNothing) {
  const std::vector<std::string> lines = {
      R"({"summary": {"frames": 40}})",   "garbage {", "", "[1, 2, 3]", "42", "null",
      R"({"route": {"reachable": true}})"};
  for (const std::string& line : lines) {
    EXPECT_FALSE(pageLine(line)) << line;
  }
}

}  // namespace microsnap::app::page_line_test
