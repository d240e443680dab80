// A script's places: `panorama NAME FILE`, `door A AZ B AZ` and `enter T
// NAME` parsed and checked line by line, each place's panorama turned so
// that the camera keeps its heading through a door, and the camera made to
// face a door it walks through.
#include <gtest/gtest.h>

#include <string>

#include "app/simulation/script.h"
#include "app/simulation/scripted_camera.h"
#include "script_test_support.h"
#include "test_errors.h"

namespace microsnap::app {
namespace {

using script_test_support::kPath;

// Two places joined by a door, lines 1 to 4; a mistake appended is on line 5.
constexpr const char* kTwoPlaces =
    "panorama out outside.jpg\n"
    "panorama in inside.jpg\n"
    "door out 90 in 0\n"
    "hold 10\n";

std::string placesErrorOf(const std::string& text) {
  return test::messageOf<ScriptError>([&] { (void)parseScript(text, kPath); });
}

std::string placesLine5(const std::string& line) {
  return placesErrorOf(std::string(kTwoPlaces) + line + "\n");
}

std::string at5(const std::string& what) {
  return std::string(kPath) + ":5: " + what;
}

TEST(PlacesScript, NamedPanoramasDoorsAndPassages) {
  const HeadlessScript s =
      parseScript(std::string(kTwoPlaces) + "enter 2 in\nenter 5.5 out\n", kPath);
  ASSERT_EQ(s.places.size(), 2u);
  EXPECT_EQ(s.places[0].name, "out");
  EXPECT_EQ(s.places[1].panorama, "scripts/inside.jpg");  // beside the script
  EXPECT_EQ(s.panorama, "scripts/outside.jpg");           // the start place's
  // The door at 90 outside is behind the camera at 0 + 180 inside: the
  // inside's panorama is turned by 90 - 0 - 180.
  EXPECT_DOUBLE_EQ(s.places[0].yawOffset_deg, 0.0);
  EXPECT_DOUBLE_EQ(s.places[1].yawOffset_deg, -90.0);
  ASSERT_EQ(s.passages.size(), 2u);
  EXPECT_EQ(s.passages[0].from, 0);
  EXPECT_EQ(s.passages[1].from, 1);
  EXPECT_EQ(s.placeAt(0), 0);
  EXPECT_EQ(s.placeAt(1.99), 0);
  EXPECT_EQ(s.placeAt(2), 1);
  EXPECT_EQ(s.placeAt(5.5), 0);
  // Where each passage's door is in the world, on the side left from.
  EXPECT_DOUBLE_EQ(s.doorAzimuth_deg(s.passages[0]), 90.0);
  EXPECT_DOUBLE_EQ(s.doorAzimuth_deg(s.passages[1]), -90.0);
  // One unnamed panorama is one place, as before.
  EXPECT_TRUE(parseScript("panorama p.jpg\nhold 1\n", kPath).places.empty());
}

TEST(PlacesScript, MistakesAreNamedByLine) {
  EXPECT_EQ(placesErrorOf("panorama p.jpg\npanorama b q.jpg\nhold 1\n"),
            std::string(kPath) +
                ":2: panorama: given twice (first at line 1); several places each need a name: "
                "'panorama NAME FILE'");
  EXPECT_EQ(placesLine5("panorama in again.jpg"),
            at5("panorama: place 'in' is named twice (first at line 2)"));
  EXPECT_EQ(placesLine5("panorama 2nd x.jpg"),
            at5("panorama: '2nd' is not a place name (a letter, then letters, digits or _)"));
  EXPECT_EQ(placesLine5("panorama a b c"),
            at5("panorama: expected 'panorama FILE', or 'panorama NAME FILE' for each place, got "
                "'a b c'"));
  EXPECT_EQ(placesLine5("door out 10 attic 0"),
            at5("door: no place 'attic' (name it first: 'panorama attic FILE')"));
  EXPECT_EQ(placesLine5("door in 10 in 20"),
            at5("door: a door joins two places, not 'in' to itself"));
  EXPECT_EQ(placesLine5("door in 10 out 20"),
            at5("door: 'in' and 'out' are already joined (through the doors before this line); "
                "the doors must form no loop"));
  EXPECT_NE(placesLine5("door out nan in 0").find("azimuth: expected a finite number"),
            std::string::npos);
  EXPECT_NE(placesLine5("door out 1e999 in 0").find("azimuth"), std::string::npos);
  EXPECT_EQ(placesLine5("door out 90 in"),
            at5("door: expected 4 arguments (place, azimuth, place, azimuth), got 3"));
  EXPECT_EQ(placesLine5("enter 2 attic"),
            at5("enter: no place 'attic' (name it first: 'panorama attic FILE')"));
  EXPECT_NE(placesLine5("enter -1 in").find("time"), std::string::npos);
  EXPECT_NE(placesLine5("enter inf in").find("time"), std::string::npos);
  EXPECT_EQ(placesLine5("enter 11 in"),
            at5("enter: time 11 s is beyond the end of the motion (10 s)"));
  EXPECT_EQ(placesErrorOf(std::string(kTwoPlaces) + "enter 3 in\nenter 2 out\n"),
            std::string(kPath) +
                ":6: enter: passages come in time order: this one is not after the one at line 5");
  // From `out` there is no door to `out`; the third place has no door at all.
  EXPECT_EQ(placesLine5("enter 2 out"),
            at5("enter: no door from 'out' (where the camera is then) to 'out'"));
  EXPECT_EQ(
      placesErrorOf(std::string(kTwoPlaces) + "panorama attic a.jpg\nenter 2 attic\n"),
      std::string(kPath) + ":6: enter: no door from 'out' (where the camera is then) to 'attic'");
  EXPECT_EQ(placesLine5("room 5"),
            at5("room: a camera that moves is for one place; places are at infinity"));
  std::string many = "hold 1\n";
  for (int i = 0; i < 17; ++i) many += "panorama p" + std::to_string(i) + " x.jpg\n";
  EXPECT_EQ(placesErrorOf(many), std::string(kPath) + ":18: panorama: more than 16 places");
}

// Through a door the camera keeps its heading and sees the other panorama;
// it must face the door to walk through it.
TEST(PlacesScript, TheCameraFacesTheDoorAndSeesTheOtherPlace) {
  const std::string pano =
      std::string(MICROSNAP_TEST_ASSETS) + "/pannellum/examplepano_4096x2048.jpg";
  const std::string room =
      std::string(MICROSNAP_TEST_ASSETS) + "/abandoned_room/abandoned_room_2048x1024.jpg";
  const std::string head = "panorama out " + pano + "\npanorama in " + room +
                           "\ndoor out 90 in 0\ncamera 160 120 60\nstart 80 0\n";
  const HeadlessScript s = parseScript(head + "hold 2\nenter 1 in\n", kPath);
  const ScriptedCamera camera(s);
  const cv::Mat before = camera.render(0.5), after = camera.render(1.5);
  // The room seen through the door is the room's panorama at heading 80:
  // 80 - (-90) = 170 in its own azimuths.
  HeadlessScript alone =
      parseScript("panorama " + room + "\ncamera 160 120 60\nstart 170 0\nhold 1\n", kPath);
  const cv::Mat inside = ScriptedCamera(alone).render(0.5);
  EXPECT_EQ(cv::norm(after, inside, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(before, after, cv::NORM_L1), 0.0);

  // At heading 80 the door at 90 is 10 degrees off; at 160 it is 70.
  const std::string turned = head + "rotate 80 0 1\nhold 1\nenter 1.5 in\n";
  EXPECT_EQ(test::messageOf<ScriptError>([&] { ScriptedCamera c(parseScript(turned, kPath)); }),
            std::string(kPath) +
                ":8: enter: at 1.5 s the camera looks 70 degrees away from the door of 'out' (its "
                "heading is 160, the door's 90 in the world); it must face the door (within 45 "
                "degrees)");
}

}  // namespace
}  // namespace microsnap::app
