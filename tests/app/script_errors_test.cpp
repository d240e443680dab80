// The headless script parser's refusals: every kind of mistake is "FILE:LINE: what was wrong".
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "app/simulation/script.h"
#include "script_test_support.h"
#include "test_errors.h"

namespace microsnap::app {
namespace {

using script_test_support::kMinimal;
using script_test_support::kPath;

// The message of the ScriptError that parsing `text` throws, or "" if none.
std::string scriptErrorOf(const std::string& text) {
  return test::messageOf<ScriptError>([&] { (void)parseScript(text, kPath); });
}

// The same for a mistake appended to a minimal valid script (so at line 3).
std::string errorOfLine(const std::string& line) {
  return scriptErrorOf(kMinimal + line + "\n");
}

// The message a mistake on line 3 gets.
std::string at3(const std::string& what) {
  return std::string(kPath) + ":3: " + what;
}

TEST(ScriptError, MessageStartsWithFileAndLine) {
  const ScriptError e("dir/x.msnap", 12, "fps: something");
  EXPECT_STREQ(e.what(), "dir/x.msnap:12: fps: something");
  EXPECT_EQ(e.file, "dir/x.msnap");
  EXPECT_EQ(e.line, 12);
}

TEST(ScriptError, CarriesTheFileAndLineOfTheMistake) {
  try {
    (void)parseScript("panorama p.jpg\n\nhold 1\nfps 0\n", "s/x.msnap");
    FAIL() << "no ScriptError";
  } catch (const ScriptError& e) {
    EXPECT_EQ(e.file, "s/x.msnap");
    EXPECT_EQ(e.line, 4);
  }
}

TEST(ScriptErrors, PersonsAreBoundedPatchesInTime) {
  EXPECT_NE(errorOfLine("person 10 0 5 20 2 0").find("7 numbers"), std::string::npos);
  EXPECT_NE(errorOfLine("person nan 0 5 20 2 0 3").find("azimuth"), std::string::npos);
  EXPECT_NE(errorOfLine("person 10 81 5 20 2 0 3").find("elevation"), std::string::npos);
  EXPECT_NE(errorOfLine("person 10 0 0 20 2 0 3").find("width"), std::string::npos);
  EXPECT_NE(errorOfLine("person 10 0 5 1e400 2 0 3").find("height"), std::string::npos);
  EXPECT_NE(errorOfLine("person 10 0 5 20 inf 0 3").find("speed"), std::string::npos);
  EXPECT_EQ(errorOfLine("person 10 0 5 20 2 3 3"), at3("person: 'to' must be after 'from'"));
  EXPECT_NE(errorOfLine("person 10 70 5 40 2 0 3").find("pole"), std::string::npos);
  EXPECT_EQ(errorOfLine("person 10 0 5 20 2 11 12"),
            at3("person: time 11 s is beyond the end of the motion (10 s)"));
  const HeadlessScript s =
      parseScript(std::string(kMinimal) + "person 350 -5 10 30 4 1 3\n", kPath);
  ASSERT_EQ(s.persons.size(), 1u);
  const HeadlessScript::Person& p = s.persons[0];
  auto at = [](double az, double el) {
    return features::Bearing{features::degToRad(az), features::degToRad(el)};
  };
  EXPECT_TRUE(p.covers(at(352, -5), 1.0));         // the centre at 350 at t = 1
  EXPECT_TRUE(p.covers(at(-2, 9), 2.0));           // at 354 at t = 2: across the seam
  EXPECT_FALSE(p.covers(at(350, -5), 3.0));        // gone at `to`
  EXPECT_FALSE(p.covers(at(350, -5), 0.5));        // not yet
  EXPECT_FALSE(p.covers(at(350, 11), 1.0));        // above its head
  EXPECT_TRUE(p.covers(at(350, 10.5), 1.0, 1.0));  // within a margin
}

TEST(ScriptErrors, KidnapsMapsAndRelocalizedExpectations) {
  EXPECT_EQ(errorOfLine("kidnap"),
            at3("kidnap: expected 'kidnap T' or 'kidnap T to YAW PITCH [ROLL]', got ''"));
  EXPECT_EQ(errorOfLine("kidnap 2 at 10 0"), at3("kidnap: expected 'to' after the time, got 'at'"));
  EXPECT_NE(errorOfLine("kidnap nan").find("time"), std::string::npos);
  EXPECT_NE(errorOfLine("kidnap 2 to 10 61").find("pitch"), std::string::npos);
  EXPECT_NE(errorOfLine("kidnap 2 to 1e400 0").find("yaw"), std::string::npos);
  EXPECT_EQ(errorOfLine("kidnap 11"),
            at3("kidnap: time 11 s is beyond the end of the motion (10 s)"));
  EXPECT_EQ(scriptErrorOf(std::string(kMinimal) + "kidnap 5\nkidnap 4\n"),
            at3("kidnap: kidnaps come in time order: this one is not after the one at line 3")
                .replace(std::string(kPath).size() + 1, 1, "4"));
  EXPECT_EQ(errorOfLine("map"), at3("map: expected 1 argument (the saved map's path), got 0"));
  EXPECT_EQ(scriptErrorOf(std::string(kMinimal) + "map a.map\nmap b.map\n"),
            std::string(kPath) + ":4: map: given twice (first at line 3)");
  EXPECT_EQ(errorOfLine("expect relocalized within 5"),
            at3("expect relocalized: expected 'relocalized within DEG by T', got 'relocalized "
                "within 5'"));
  EXPECT_NE(errorOfLine("expect relocalized within -1 by 2").find("tolerance"), std::string::npos);
  // A kidnap without `to` is drawn from the seed: the same script, the same yaw.
  const HeadlessScript a = parseScript(std::string(kMinimal) + "kidnap 5\nmap m.map\n", kPath);
  const HeadlessScript b = parseScript(std::string(kMinimal) + "kidnap 5\nmap m.map\n", kPath);
  const HeadlessScript c =
      parseScript(std::string(kMinimal) + "seed 2\nkidnap 5\nmap m.map\n", kPath);
  ASSERT_EQ(a.kidnaps.size(), 1u);
  EXPECT_EQ(a.kidnaps[0].yaw_deg, b.kidnaps[0].yaw_deg);
  EXPECT_NE(a.kidnaps[0].yaw_deg, c.kidnaps[0].yaw_deg);
  EXPECT_GE(a.kidnaps[0].yaw_deg, -180.0);
  EXPECT_LT(a.kidnaps[0].yaw_deg, 180.0);
  EXPECT_EQ(a.map, "scripts/m.map");  // beside the script, as the panorama
}

TEST(ScriptErrors, UnknownKeyword) {
  EXPECT_EQ(errorOfLine("rotat 10 0 1"), "scripts/test.msnap:3: unknown keyword 'rotat'");
  EXPECT_EQ(errorOfLine("FPS 30"),
            "scripts/test.msnap:3: unknown keyword 'FPS' (keywords are lowercase)");
}

TEST(ScriptErrors, MissingArgument) {
  EXPECT_EQ(errorOfLine("rotate 10 0"),
            "scripts/test.msnap:3: rotate: expected 3 numbers (yaw rate, pitch rate, duration), "
            "got 2");
  EXPECT_EQ(errorOfLine("hold"), "scripts/test.msnap:3: hold: expected 1 number (duration), got 0");
  EXPECT_EQ(errorOfLine("sway 1 2 3"),
            "scripts/test.msnap:3: sway: expected 4 numbers (yaw amplitude, pitch amplitude, "
            "period, duration), got 3");
  EXPECT_EQ(errorOfLine("camera 640 480"),
            "scripts/test.msnap:3: camera: expected 3 numbers (width, height, horizontal field of "
            "view), got 2");
  EXPECT_EQ(errorOfLine("fps"),
            "scripts/test.msnap:3: fps: expected 1 number (frames per second), "
            "got 0");
  EXPECT_EQ(errorOfLine("start 10"),
            "scripts/test.msnap:3: start: expected 2 or 3 numbers (yaw, pitch[, roll]), got 1");
  EXPECT_EQ(errorOfLine("gyro"),
            "scripts/test.msnap:3: gyro: expected the sample rate in Hz, then options, or none");
  EXPECT_EQ(errorOfLine("gyro 200 bias 1 2"),
            "scripts/test.msnap:3: gyro: bias expects 3 numbers, got 2");
  EXPECT_EQ(errorOfLine("gyro 200 noise"),
            "scripts/test.msnap:3: gyro: noise expects 1 number, got 0");
  EXPECT_EQ(errorOfLine("target"),
            "scripts/test.msnap:3: target: expected 'bearing AZ EL' or 'node ID'");
  EXPECT_EQ(errorOfLine("target bearing 10"),
            "scripts/test.msnap:3: target bearing: expected 2 numbers (azimuth, elevation), got 1");
  EXPECT_EQ(errorOfLine("target node"),
            "scripts/test.msnap:3: target node: expected 1 number (node id), got 0");
  EXPECT_EQ(errorOfLine("target node 1 at"),
            "scripts/test.msnap:3: target node: expected 1 number after 'at' (time), got 0");
  EXPECT_EQ(errorOfLine("expect route_rotation 90 within 2"),
            "scripts/test.msnap:3: expect route_rotation: expected 'route_rotation DEG within TOL "
            "at T', got 'route_rotation 90 within 2'");
  EXPECT_EQ(errorOfLine("expect loop_closed 400"),
            "scripts/test.msnap:3: expect loop_closed: expected 'loop_closed by ANGLE', got "
            "'loop_closed 400'");
  EXPECT_EQ(
      errorOfLine("expect"),
      "scripts/test.msnap:3: expect: expected route_rotation, loop_closed, "
      "no_false_closures, route_error, orientation_error, gyro_bias, gyro_scale, clock_offset or "
      "relocalized");
  EXPECT_EQ(errorOfLine("expect route_error 3"),
            "scripts/test.msnap:3: expect route_error: expected 'route_error below DEG', got "
            "'route_error 3'");
  EXPECT_EQ(errorOfLine("gyro none noise 1"), "scripts/test.msnap:3: gyro: none takes no options");
  EXPECT_EQ(errorOfLine("param guardThreshold"),
            "scripts/test.msnap:3: param: expected 2 arguments (name, value), got 1");
  EXPECT_EQ(scriptErrorOf("panorama\nhold 1\n"),
            "scripts/test.msnap:1: panorama: expected 'panorama FILE', or 'panorama NAME FILE' for "
            "each place, got ''");
}

TEST(ScriptErrors, ExtraArgument) {
  EXPECT_EQ(errorOfLine("hold 1 2"),
            "scripts/test.msnap:3: hold: expected 1 number (duration), got 2");
  EXPECT_EQ(errorOfLine("rotate 10 0 1 5"),
            "scripts/test.msnap:3: rotate: expected 3 numbers (yaw rate, pitch rate, duration), "
            "then nothing or 'roll' and a roll rate, got '5'");
  EXPECT_EQ(errorOfLine("rotate 10 0 1 roll"),
            "scripts/test.msnap:3: rotate: expected 1 number after 'roll' (roll rate), got 0");
  EXPECT_EQ(errorOfLine("rotate 10 0 1 roll 5 6"),
            "scripts/test.msnap:3: rotate: expected 1 number after 'roll' (roll rate), got 2");
  EXPECT_EQ(errorOfLine("sway 1 2 3 4 pitch 5"),
            "scripts/test.msnap:3: sway: expected 4 numbers (yaw amplitude, pitch amplitude, "
            "period, duration), then nothing or 'roll' and a roll amplitude, got 'pitch'");
  EXPECT_EQ(errorOfLine("start 1 2 3 4"),
            "scripts/test.msnap:3: start: expected 2 or 3 numbers (yaw, pitch[, roll]), got 4");
  // Two words are a named place, which alone (no second place, no door) is
  // a path with a space more likely than a world of places.
  EXPECT_EQ(scriptErrorOf("panorama my pano.jpg\nhold 1\n"),
            "scripts/test.msnap:1: panorama: 'my' is the only place named: names are for several "
            "places joined by doors; one panorama is 'panorama FILE' (a path without spaces)");
  EXPECT_EQ(scriptErrorOf("panorama my own pano.jpg\nhold 1\n"),
            "scripts/test.msnap:1: panorama: expected 'panorama FILE', or 'panorama NAME FILE' for "
            "each place, got 'my own pano.jpg'");
  EXPECT_EQ(errorOfLine("target bearing 10 0 5"),
            "scripts/test.msnap:3: target bearing: expected 'at T' or the end of the line, got "
            "'5'");
  EXPECT_EQ(errorOfLine("target node 1 at 2 3"),
            "scripts/test.msnap:3: target node: expected 1 number after 'at' (time), got 2");
  EXPECT_EQ(errorOfLine("expect no_false_closures now"),
            "scripts/test.msnap:3: expect no_false_closures: expected 'no_false_closures (nothing "
            "more)', got 'no_false_closures now'");
  EXPECT_EQ(errorOfLine("param mode fast slow"),
            "scripts/test.msnap:3: param: expected 2 arguments (name, value), got 3");
}

TEST(ScriptErrors, NotANumber) {
  EXPECT_EQ(errorOfLine("fps 12x"), "scripts/test.msnap:3: fps: expected a number, got '12x'");
  EXPECT_EQ(errorOfLine("fps 1e999x"),
            "scripts/test.msnap:3: fps: expected a number, got '1e999x'");
  EXPECT_EQ(errorOfLine("fps +24"), "scripts/test.msnap:3: fps: expected a number, got '+24'");
  EXPECT_EQ(errorOfLine("fps nan"),
            "scripts/test.msnap:3: fps: expected a finite number, got 'nan'");
  EXPECT_EQ(errorOfLine("rotate 10 0 1 roll nan"),
            "scripts/test.msnap:3: rotate: roll rate: expected a finite number, got 'nan'");
  EXPECT_EQ(errorOfLine("sway 1 1 1 1 roll lots"),
            "scripts/test.msnap:3: sway: roll amplitude: expected a number, got 'lots'");
  EXPECT_EQ(errorOfLine("start inf 0"),
            "scripts/test.msnap:3: start: yaw: expected a finite number, got 'inf'");
  EXPECT_EQ(errorOfLine("camera 640.5 480 60"),
            "scripts/test.msnap:3: camera: width: expected a whole number, got '640.5'");
  EXPECT_EQ(errorOfLine("jpeg high"),
            "scripts/test.msnap:3: jpeg: expected a whole number, got 'high'");
  EXPECT_EQ(errorOfLine("seed -1"),
            "scripts/test.msnap:3: seed: expected a whole number, got '-1'");
  EXPECT_EQ(errorOfLine("rotate 10 zero 1"),
            "scripts/test.msnap:3: rotate: pitch rate: expected a number, got 'zero'");
  EXPECT_EQ(errorOfLine("gyro 200 bias 1 y 3"),
            "scripts/test.msnap:3: gyro: bias y: expected a number, got 'y'");
  EXPECT_EQ(errorOfLine("target node 1.5"),
            "scripts/test.msnap:3: target node: id: expected a whole number, got '1.5'");
  EXPECT_EQ(errorOfLine("expect loop_closed by many"),
            "scripts/test.msnap:3: expect loop_closed: angle: expected a number, got 'many'");
}

TEST(ScriptErrors, NumberOutOfRange) {
  EXPECT_EQ(errorOfLine("fps 0"), at3("fps: '0' is out of range (0, 240]"));
  EXPECT_EQ(errorOfLine("fps 240.5"), at3("fps: '240.5' is out of range (0, 240]"));
  EXPECT_EQ(errorOfLine("fps 1e999"), at3("fps: '1e999' is out of range (0, 240]"));
  EXPECT_EQ(errorOfLine("camera 8 480 60"), at3("camera: width: '8' is out of range 16..4096"));
  EXPECT_EQ(errorOfLine("camera 640 4097 60"),
            at3("camera: height: '4097' is out of range 16..4096"));
  EXPECT_EQ(errorOfLine("camera 640 480 180"),
            at3("camera: field of view: '180' is out of range [1, 179]"));
  EXPECT_EQ(errorOfLine("jpeg 101"), at3("jpeg: '101' is out of range 0..100"));
  EXPECT_EQ(errorOfLine("seed 18446744073709551616"),
            at3("seed: '18446744073709551616' is out of range 0..18446744073709551615"));
  EXPECT_EQ(errorOfLine("frame_drop 1"), at3("frame_drop: '1' is out of range [0, 1)"));
  EXPECT_EQ(errorOfLine("gyro 0"), at3("gyro: rate: '0' is out of range (0, 10000]"));
  EXPECT_EQ(errorOfLine("gyro 200 noise -0.1"),
            at3("gyro: noise: '-0.1' is out of range [0, 100]"));
  EXPECT_EQ(errorOfLine("gyro 200 scale 0"), at3("gyro: scale: '0' is out of range (0, 10]"));
  EXPECT_EQ(errorOfLine("gyro 200 drop 1"), at3("gyro: drop: '1' is out of range [0, 1)"));
  EXPECT_EQ(errorOfLine("start 0 90"), at3("start: pitch: '90' is out of range [-89, 89]"));
  EXPECT_EQ(errorOfLine("rotate 721 0 1"),
            at3("rotate: yaw rate: '721' is out of range [-720, 720]"));
  EXPECT_EQ(errorOfLine("rotate 10 -721 1"),
            at3("rotate: pitch rate: '-721' is out of range [-720, 720]"));
  EXPECT_EQ(errorOfLine("rotate 10 0 0"), at3("rotate: duration: '0' is out of range (0, 3600]"));
  EXPECT_EQ(errorOfLine("rotate 10 0 1 roll 721"),
            at3("rotate: roll rate: '721' is out of range [-720, 720]"));
  EXPECT_EQ(errorOfLine("rotate 10 0 1 roll -1e999"),
            at3("rotate: roll rate: '-1e999' is out of range [-720, 720]"));
  EXPECT_EQ(errorOfLine("sway 1 1 1 1 roll 91"),
            at3("sway: roll amplitude: '91' is out of range [0, 90]"));
  EXPECT_EQ(errorOfLine("sway 1 1 1 1 roll -0.5"),
            at3("sway: roll amplitude: '-0.5' is out of range [0, 90]"));
  EXPECT_EQ(errorOfLine("hold -1"), at3("hold: duration: '-1' is out of range (0, 3600]"));
  EXPECT_EQ(errorOfLine("sway 91 0 1 1"), at3("sway: yaw amplitude: '91' is out of range [0, 90]"));
  EXPECT_EQ(errorOfLine("sway 0 -1 1 1"),
            at3("sway: pitch amplitude: '-1' is out of range [0, 90]"));
  EXPECT_EQ(errorOfLine("sway 1 1 0 1"), at3("sway: period: '0' is out of range (0, 3600]"));
  EXPECT_EQ(errorOfLine("target bearing 361 0"),
            at3("target bearing: azimuth: '361' is out of range [-360, 360]"));
  EXPECT_EQ(errorOfLine("target bearing 0 -91"),
            at3("target bearing: elevation: '-91' is out of range [-90, 90]"));
  EXPECT_EQ(errorOfLine("target node -1"), at3("target node: id: '-1' must be >= 0"));
  EXPECT_EQ(errorOfLine("target node 1 at -1"),
            at3("target node: time: '-1' is out of range [0, 3600]"));
  EXPECT_EQ(errorOfLine("expect route_rotation 90 within 0 at 1"),
            at3("expect route_rotation: tolerance: '0' is out of range (0, 360]"));
  EXPECT_EQ(errorOfLine("expect loop_closed by 0"),
            at3("expect loop_closed: angle: '0' is out of range (0, 3600]"));
}

TEST(ScriptErrors, UnknownGyroOption) {
  EXPECT_EQ(errorOfLine("gyro 200 nosie 0.1"),
            "scripts/test.msnap:3: gyro: unknown option 'nosie' (expected noise, bias, scale, "
            "drop or offset)");
  EXPECT_EQ(errorOfLine("gyro 200 0.1"),
            "scripts/test.msnap:3: gyro: unknown option '0.1' (expected noise, bias, scale, "
            "drop or offset)");
}

TEST(ScriptErrors, GyroOptionGivenTwice) {
  EXPECT_EQ(errorOfLine("gyro 200 noise 0.1 scale 1 noise 0.2"),
            "scripts/test.msnap:3: gyro: option 'noise' given twice");
}

TEST(ScriptErrors, MalformedTargetOrExpectKind) {
  EXPECT_EQ(errorOfLine("target landmark 3"),
            "scripts/test.msnap:3: target: expected 'bearing' or 'node', got 'landmark'");
  EXPECT_EQ(
      errorOfLine("expect closure"),
      "scripts/test.msnap:3: expect: expected route_rotation, loop_closed, "
      "no_false_closures, route_error, orientation_error, gyro_bias, gyro_scale, clock_offset or "
      "relocalized, got 'closure'");
}

TEST(ScriptErrors, ParamNameMustBeIdentifierLike) {
  EXPECT_EQ(errorOfLine("param 2fast 1"),
            "scripts/test.msnap:3: param: '2fast' is not a name (a letter, then letters, digits or "
            "_)");
  EXPECT_EQ(errorOfLine("param guard-threshold 1"),
            "scripts/test.msnap:3: param: 'guard-threshold' is not a name (a letter, then letters, "
            "digits or _)");
}

TEST(ScriptErrors, SingleValuedKeywordGivenTwice) {
  EXPECT_EQ(scriptErrorOf("panorama p.jpg\nhold 1\nfps 24\n# again:\nfps 30\n"),
            "scripts/test.msnap:5: fps: given twice (first at line 3)");
  for (const std::string line :
       {"camera 640 480 60", "jpeg 90", "seed 3", "frame_drop 0", "gyro 200", "start 0 0"}) {
    const std::string keyword = line.substr(0, line.find(' '));
    EXPECT_EQ(errorOfLine(line + "\n" + line),
              "scripts/test.msnap:4: " + keyword + ": given twice (first at line 3)");
  }
  EXPECT_EQ(errorOfLine("panorama other.jpg"),
            "scripts/test.msnap:3: panorama: given twice (first at line 1); several places each "
            "need a name: 'panorama NAME FILE'");
}

TEST(ScriptErrors, RepeatableKeywordsMayRepeat) {
  const HeadlessScript s = parseScript(
      "panorama p.jpg\nhold 1\nhold 1\ntarget node 1\ntarget node 2\n"
      "expect no_false_closures\nexpect no_false_closures\nparam a 1\nparam a 2\n",
      kPath);
  EXPECT_EQ(s.motion.size(), 2U);
  EXPECT_EQ(s.targets.size(), 2U);
  EXPECT_EQ(s.expectations.size(), 2U);
  EXPECT_EQ(s.params.size(), 2U);
}

TEST(ScriptErrors, NoMotion) {
  EXPECT_EQ(scriptErrorOf("panorama p.jpg\nfps 24\n# nothing moves\n"),
            "scripts/test.msnap:3: the script has no motion (rotate, hold, sway or move)");
  EXPECT_EQ(scriptErrorOf("panorama p.jpg"),
            "scripts/test.msnap:1: the script has no motion (rotate, hold, sway or move)");
}

TEST(ScriptErrors, MissingPanorama) {
  EXPECT_EQ(scriptErrorOf("fps 24\nhold 1\n"),
            "scripts/test.msnap:2: the script has no panorama line");
  EXPECT_EQ(scriptErrorOf(""), "scripts/test.msnap:1: the script has no panorama line");
}

TEST(ScriptErrors, TargetTimeBeyondTheMotion) {
  EXPECT_EQ(scriptErrorOf("panorama p.jpg\nhold 4\ntarget node 2 at 4.5\nrotate 10 0 0.25\n"),
            "scripts/test.msnap:3: target: time 4.5 s is beyond the end of the motion (4.25 s)");
}

TEST(ScriptErrors, ExpectTimeBeyondTheMotion) {
  EXPECT_EQ(scriptErrorOf("panorama p.jpg\nhold 4\nexpect route_rotation 0 within 1 at 5\n"),
            "scripts/test.msnap:3: expect: time 5 s is beyond the end of the motion (4 s)");
}

TEST(ScriptErrors, EarliestLateTimeIsReported) {
  EXPECT_EQ(scriptErrorOf("panorama p.jpg\nhold 1\nexpect route_rotation 0 within 1 at 3\n"
                          "target bearing 0 0 at 2\n"),
            "scripts/test.msnap:3: expect: time 3 s is beyond the end of the motion (1 s)");
  EXPECT_EQ(scriptErrorOf("panorama p.jpg\nhold 1\ntarget bearing 0 0 at 2\n"
                          "expect route_rotation 0 within 1 at 3\n"),
            "scripts/test.msnap:3: target: time 2 s is beyond the end of the motion (1 s)");
}

}  // namespace
}  // namespace microsnap::app

namespace microsnap::app {
namespace {

// Values no experiment means were once accepted and gave empty or wrong
// results with exit 0 (`hold 1e300`, `start 1e308 -5`): each is refused by line.
TEST(ScriptBounds, AbsurdValuesAreRefusedByLine) {
  EXPECT_EQ(errorOfLine("hold 1e300"), at3("hold: duration: '1e300' is out of range (0, 3600]"));
  EXPECT_EQ(errorOfLine("start 1e308 -5"), at3("start: yaw: '1e308' is out of range [-360, 360]"));
  EXPECT_EQ(errorOfLine("start 0 -5 400"), at3("start: roll: '400' is out of range [-180, 180]"));
  EXPECT_EQ(errorOfLine("rotate 30 0 1e300"),
            at3("rotate: duration: '1e300' is out of range (0, 3600]"));
  EXPECT_EQ(errorOfLine("sway 5 5 1e300 2"),
            at3("sway: period: '1e300' is out of range (0, 3600]"));
  EXPECT_EQ(errorOfLine("gyro 200 bias 1e300 0 0"),
            at3("gyro: bias x: '1e300' is out of range [-100, 100]"));
  EXPECT_EQ(errorOfLine("gyro 200 noise 1e300"),
            at3("gyro: noise: '1e300' is out of range [0, 100]"));
  EXPECT_EQ(errorOfLine("camera 640 480 179.9"),
            at3("camera: field of view: '179.9' is out of range [1, 179]"));
  EXPECT_EQ(errorOfLine("expect route_rotation 1e300 within 5 at 1"),
            at3("expect route_rotation: rotation: '1e300' is out of range [-3600, 3600]"));
  EXPECT_EQ(errorOfLine("target node 1 at 1e300"),
            at3("target node: time: '1e300' is out of range [0, 3600]"));
  // Each segment may be long; together they may not be longer than an hour.
  EXPECT_EQ(scriptErrorOf("panorama p.jpg\nhold 3000\nrotate 10 0 601\n"),
            std::string(kPath) +
                ":3: the motion lasts more than 3600 s by here; a script is an "
                "experiment of minutes");
  EXPECT_EQ(scriptErrorOf("panorama p.jpg\nhold 3000\nrotate 10 0 600\n"), "");
}

TEST(ScriptBounds, AScriptThatIsNotAFileIsNamed) {
  const std::string fifo = std::filesystem::temp_directory_path() /
                           ("microsnap_script_fifo_" + std::to_string(::getpid()));
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string message;
  try {
    (void)loadScript(fifo);  // once waited for a writer, for ever
  } catch (const ScriptError& e) {
    message = e.what();
  }
  std::filesystem::remove(fifo);
  EXPECT_EQ(message, fifo + ":0: is not a regular file");
}

// ---------------------------------------------------------------- expectation files

std::string expectationErrorOf(const std::string& text) {
  return test::messageOf<ScriptError>([&] { (void)parseExpectations(text, "r.expect"); });
}

TEST(ExpectationFile, TakesExpectAndTargetLinesOfTheScriptGrammar) {
  const ExpectationFile f = parseExpectations(
      "# scored\ntarget bearing 5 -5 at 0.5\n\nexpect no_false_closures\n"
      "expect route_rotation -90 within 6 at 3.5\nexpect orientation_error below 2\n",
      "r.expect");
  ASSERT_EQ(f.targets.size(), 1u);
  EXPECT_EQ(f.targets[0].azimuth_deg, 5.0);
  ASSERT_EQ(f.expectations.size(), 3u);
  EXPECT_EQ(f.expectations[1].kind, Expectation::Kind::RouteRotation);
  EXPECT_EQ(f.expectations[1].line, 5);
  EXPECT_EQ(f.expectations[2].value_deg, 2.0);
  EXPECT_TRUE(parseExpectations("", "empty.expect").expectations.empty());
}

TEST(ExpectationFile, RefusesScriptLinesAndBadExpectationsByLine) {
  EXPECT_EQ(expectationErrorOf("expect no_false_closures\nfps 30\n"),
            "r.expect:2: 'fps' belongs in a script; an expectation file has only expect and "
            "target lines");
  EXPECT_EQ(expectationErrorOf("panorama p.jpg\n"),
            "r.expect:1: 'panorama' belongs in a script; an expectation file has only expect "
            "and target lines");
  EXPECT_NE(expectationErrorOf("expect route_error below nan\n").find("r.expect:1: "),
            std::string::npos);
  EXPECT_NE(expectationErrorOf("expect route_error below 1e400\n").find("r.expect:1: "),
            std::string::npos);
  EXPECT_NE(expectationErrorOf("expect orientation_error below -1\n").find("r.expect:1: "),
            std::string::npos);
  EXPECT_NE(expectationErrorOf("\nexpect nothing_like_this\n").find("r.expect:2: expect: "),
            std::string::npos);
  EXPECT_NE(expectationErrorOf("nonsense 1\n").find("r.expect:1: unknown keyword 'nonsense'"),
            std::string::npos);
  EXPECT_EQ(
      expectationErrorOf("expect gyro_bias 0.05\n"),
      "r.expect:1: expect gyro_bias: expected 'gyro_bias within DEG_S', got 'gyro_bias 0.05'");
  EXPECT_NE(expectationErrorOf("expect gyro_scale within nan\n").find("r.expect:1: "),
            std::string::npos);
  EXPECT_NE(expectationErrorOf("expect gyro_scale within 0\n").find("r.expect:1: "),
            std::string::npos);
  EXPECT_NE(expectationErrorOf("expect gyro_scale within 101\n").find("r.expect:1: "),
            std::string::npos);
  EXPECT_EQ(test::messageOf<ScriptError>([] { (void)loadExpectations("/no/such.expect"); }),
            "/no/such.expect:0: no such expectation file");
}

TEST(ScriptErrors, MoveNeedsARoomAndStaysWellInsideIt) {
  EXPECT_EQ(errorOfLine("move 1 0 0 2"),
            "scripts/test.msnap:3: move: the camera can only move in a room: give its radius "
            "first ('room RADIUS', metres: the panorama's distance)");
  // 80% of a 5 m room is 4 m: the path's far end is what counts, summed over the moves.
  EXPECT_EQ(errorOfLine("room 5\nmove 3 0 0 1\nmove 0 3 0 1"),
            "scripts/test.msnap:5: move: this takes the camera 4.24264 m from the room's centre; "
            "it must stay within 4 m (80% of the room's radius 5 m)");
  EXPECT_EQ(errorOfLine("room 5\nmove 4 0 0 1\nmove -4 0 0 1"), "");
  EXPECT_EQ(errorOfLine("room 5\nmove 0 0 -4.01 1"),
            "scripts/test.msnap:4: move: this takes the camera 4.01 m from the room's centre; it "
            "must stay within 4 m (80% of the room's radius 5 m)");
}

TEST(ScriptErrors, RoomAndMoveValuesAreBounded) {
  EXPECT_EQ(errorOfLine("room"), at3("room: expected 1 number (radius, metres), got 0"));
  EXPECT_EQ(errorOfLine("room 5 6"), at3("room: expected 1 number (radius, metres), got 2"));
  EXPECT_EQ(errorOfLine("room 0.4"), at3("room: radius: '0.4' is out of range [0.5, 1000]"));
  EXPECT_EQ(errorOfLine("room 1e300"), at3("room: radius: '1e300' is out of range [0.5, 1000]"));
  EXPECT_EQ(errorOfLine("room nan"), at3("room: radius: expected a finite number, got 'nan'"));
  EXPECT_EQ(errorOfLine("room 5\nroom 6"),
            "scripts/test.msnap:4: room: given twice (first at line 3)");
  EXPECT_EQ(errorOfLine("move 1 0 0"),
            at3("move: expected 4 numbers (dx, dy, dz: metres; duration), got 3"));
  EXPECT_EQ(errorOfLine("move 1 0 0 1 2"),
            at3("move: expected 4 numbers (dx, dy, dz: metres; duration), got 5"));
  EXPECT_EQ(errorOfLine("move nan 0 0 1"), at3("move: dx: expected a finite number, got 'nan'"));
  EXPECT_EQ(errorOfLine("move 0 -inf 0 1"), at3("move: dy: expected a finite number, got '-inf'"));
  EXPECT_EQ(errorOfLine("move 0 0 1001 1"), at3("move: dz: '1001' is out of range [-1000, 1000]"));
  EXPECT_EQ(errorOfLine("move 0 0 1 -1"), at3("move: duration: '-1' is out of range (0, 3600]"));
  EXPECT_EQ(errorOfLine("move 0 0 1 3601"),
            at3("move: duration: '3601' is out of range (0, 3600]"));
}

TEST(ScriptErrors, TheGyrosClockOffsetAndItsExpectationAreBounded) {
  EXPECT_EQ(errorOfLine("gyro 200 offset 250.5"),
            at3("gyro: offset: '250.5' is out of range [-250, 250]"));
  EXPECT_EQ(errorOfLine("gyro 200 offset nan"),
            at3("gyro: offset: expected a finite number, got 'nan'"));
  EXPECT_EQ(errorOfLine("gyro 200 offset"), at3("gyro: offset expects 1 number, got 0"));
  EXPECT_EQ(errorOfLine("gyro 200 offset 1 offset 2"), at3("gyro: option 'offset' given twice"));
  EXPECT_EQ(
      errorOfLine("expect clock_offset 40"),
      at3("expect clock_offset: expected 'clock_offset MS within TOL', got 'clock_offset 40'"));
  EXPECT_EQ(errorOfLine("expect clock_offset 2001 within 5"),
            at3("expect clock_offset: offset: '2001' is out of range [-2000, 2000]"));
  EXPECT_EQ(errorOfLine("expect clock_offset 40 within 0"),
            at3("expect clock_offset: tolerance: '0' is out of range (0, 1000]"));
  EXPECT_EQ(errorOfLine("expect clock_offset -inf within 5"),
            at3("expect clock_offset: offset: expected a finite number, got '-inf'"));
  const HeadlessScript s = parseScript(std::string(kMinimal) +
                                           "gyro 200 offset -12.5\n"
                                           "expect clock_offset -12 within 2\n",
                                       kPath);
  EXPECT_EQ(s.gyro.offset_ms, -12.5);
  ASSERT_EQ(s.expectations.size(), 1u);
  EXPECT_EQ(s.expectations[0].kind, Expectation::Kind::ClockOffsetWithin);
  EXPECT_EQ(s.expectations[0].value_deg, -12.0);
  EXPECT_EQ(s.expectations[0].tolerance_deg, 2.0);
}

}  // namespace
}  // namespace microsnap::app
