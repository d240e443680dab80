// The headless script: a repeatable experiment on the virtual panorama camera.
// Format and semantics: docs/HEADLESS.md.
#pragma once

#include <cstdint>
#include <opencv2/core/matx.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "features/camera_model.h"

namespace microsnap::app {

// A mistake in a script: the message starts with "FILE:LINE: ".
struct ScriptError : std::runtime_error {
  ScriptError(const std::string& file, int line, const std::string& what);
  std::string file;
  int line;
};

struct GyroModel {
  double rate_hz = 200.0;               // samples per second; 0: no gyroscope (`gyro none`)
  double noise_deg_s = 0.0;             // white noise, standard deviation per axis
  cv::Vec3d bias_deg_s{0.0, 0.0, 0.0};  // constant, camera axes x (right), y (down), z (fwd)
  double scale = 1.0;                   // measured = scale * true + bias + noise
  double dropProbability = 0.0;         // each sample lost with this probability
  // The gyro's clock minus the camera's: a reading taken at t is stamped t + offset.
  double offset_ms = 0.0;
};

struct MotionSegment {
  enum class Kind { Rotate, Hold, Sway, Move };
  Kind kind = Kind::Hold;
  double yawRate_deg_s = 0.0;  // Rotate
  double pitchRate_deg_s = 0.0;
  double rollRate_deg_s = 0.0;
  double yawAmplitude_deg = 0.0;  // Sway: yaw += A sin(2 pi t / P), pitch += B sin(4 pi t / P),
  double pitchAmplitude_deg = 0.0;  // roll += C sin(2 pi t / P)
  double rollAmplitude_deg = 0.0;
  double period_s = 1.0;
  // Move: the camera's centre goes this far in a straight line, metres in the
  // world frame (x right, y down, z forward at yaw 0), without turning.
  double dx_m = 0.0, dy_m = 0.0, dz_m = 0.0;
  double duration_s = 0.0;
  int line = 0;
};

// The camera moved to another orientation at once, which the gyro does not
// see (a robot picked up and put down elsewhere): `kidnap T [to YAW PITCH
// [ROLL]]`, without `to` at a yaw drawn from the script's seed (pitch and
// roll 0).
struct Kidnap {
  double at_s = 0.0;
  double yaw_deg = 0.0, pitch_deg = 0.0, roll_deg = 0.0;  // where the camera looks after it
  int line = 0;
};

struct TargetSelection {
  enum class Kind { Bearing, Node };
  Kind kind = Kind::Bearing;
  double azimuth_deg = 0.0;  // Bearing: the node nearest to this world bearing
  double elevation_deg = 0.0;
  long nodeId = -1;   // Node
  double at_s = 0.0;  // takes effect from this time on
  int line = 0;
};

struct Expectation {
  enum class Kind {
    RouteRotation,    // the route's net yaw rotation at time at_s is value_deg +- tolerance_deg
    LoopClosedBy,     // a loop closure is accepted before the camera has turned value_deg in yaw
    NoFalseClosures,  // no accepted closure merges bearings more than 1 degree apart
    RouteErrorBelow,  // the route's mean error against the true rotation is at most value_deg
    OrientationErrorBelow,  // the orientation estimate is never farther than value_deg from the
                            // truth
    GyroBiasWithin,         // the gyro calibration's final bias is within value_deg deg/s per axis
    GyroScaleWithin,        // its final scale, on the axes it fitted, is within value_deg percent
    ClockOffsetWithin,  // the gyro's clock offset was estimated as value_deg ms +- tolerance_deg
    RelocalizedBy       // by at_s, the orientation was relocalized (after the last loss) and is
                        // within value_deg of the truth there
  };
  Kind kind = Kind::NoFalseClosures;
  double value_deg = 0.0;
  double tolerance_deg = 0.0;
  double at_s = 0.0;
  int line = 0;
};

struct ScriptParam {
  std::string name;   // a stage parameter, e.g. "guardThreshold"
  std::string value;  // checked by whoever applies it
  int line = 0;
};

struct HeadlessScript {
  std::string path;      // the script file, for messages
  std::string panorama;  // resolved: relative paths are taken from the script's folder
  // Places (thesis 6.4's rooms joined by a door).  `panorama NAME FILE` names
  // a place's panorama (the first named is where the camera starts; then
  // `panorama` above is its file), `door A AZ B AZ` joins places A and B at
  // those azimuths of their panoramas, and `enter T NAME` walks the camera
  // through the door of its place into NAME at T seconds.  The camera keeps
  // its heading through the door: it arrives at NAME's door looking into the
  // room, so each place's panorama is turned by its own yaw offset (world
  // azimuth = panorama azimuth + offset; the start place's is 0).  Empty
  // without names: one place, the one panorama.
  struct Place {
    std::string name, panorama;
    double yawOffset_deg = 0;
    int line = 0;
  };
  std::vector<Place> places;
  struct Door {
    int a = 0, b = 0;                           // indices into places
    double azimuthA_deg = 0, azimuthB_deg = 0;  // where it is in each panorama
    int line = 0;
  };
  std::vector<Door> doors;
  struct Passage {
    double at_s = 0;
    int from = 0, to = 0;  // places
    int door = 0;          // index into doors
    int line = 0;
  };
  std::vector<Passage> passages;  // in time order
  // The place the camera is in at t_s (an index into places; 0 without).
  [[nodiscard]] int placeAt(double t_s) const;
  // Where a passage's door lies in the world (degrees of azimuth), on the
  // side the camera leaves from.
  [[nodiscard]] double doorAzimuth_deg(const Passage& p) const;
  int width = 640;
  int height = 480;
  double hfov_deg = 60.0;
  double fps = 24.0;
  int jpegQuality = 90;  // 0: no JPEG round trip
  std::uint64_t seed = 1;
  double frameDropProbability = 0.0;
  GyroModel gyro;
  double startYaw_deg = 0.0, startPitch_deg = 0.0, startRoll_deg = 0.0;
  // The panorama painted on a sphere of this radius (metres) about its
  // centre, where the camera starts: what a `move` needs to show parallax.
  // 0: at infinity (no move allowed), the camera only turns.
  double roomRadius_m = 0.0;
  std::vector<MotionSegment> motion;
  std::vector<Kidnap> kidnaps;  // in time order
  // `map FILE`: the run starts on this saved map (resolved like the panorama).
  std::string map;
  // Times [from, to) in which the view shows nothing to track (a ceiling, a
  // covered lens): frames render flat grey while the motion and the gyro go on.
  struct Featureless {
    double from_s = 0, to_s = 0;
    int line = 0;
  };
  std::vector<Featureless> featureless;
  [[nodiscard]] bool isFeatureless(double t_s) const;
  // `person AZ EL WIDTH HEIGHT SPEED FROM TO`: something that walks through
  // the scene (thesis 6.4's person), a textured patch WIDTH x HEIGHT degrees
  // whose centre is at (AZ, EL) at FROM seconds and moves SPEED deg/s in
  // azimuth, painted over the view from FROM to TO.  Its features are real
  // to the pipeline and never seen again once it has gone.
  struct Person {
    double azimuth_deg = 0, elevation_deg = 0, width_deg = 0, height_deg = 0, speed_deg_s = 0;
    double from_s = 0, to_s = 0;
    int line = 0;
    // Whether it covers bearing b at t_s (grown by margin_deg on each side).
    [[nodiscard]] bool covers(const features::Bearing& b, double t_s, double margin_deg = 0) const;
  };
  std::vector<Person> persons;
  std::vector<TargetSelection> targets;
  std::vector<Expectation> expectations;
  std::vector<ScriptParam> params;

  [[nodiscard]] double duration_s() const;  // sum of the motion segments
  [[nodiscard]] bool moves() const;         // any `move` segment
};

// Parses script text; `path` names it in errors and anchors relative panorama
// paths.  Throws ScriptError for the first problem found.
HeadlessScript parseScript(const std::string& text, const std::string& path);
// Reads and parses a file; a missing or unreadable file is a ScriptError at line 0.
HeadlessScript loadScript(const std::string& path);

// What a recording is scored against (`microsnap replay --expect FILE`): a
// file of the script grammar's `expect` and `target` lines (and comments);
// any other keyword is refused by line.
struct ExpectationFile {
  std::string path;
  std::vector<TargetSelection> targets;
  std::vector<Expectation> expectations;
};
ExpectationFile parseExpectations(const std::string& text, const std::string& path);
ExpectationFile loadExpectations(const std::string& path);

}  // namespace microsnap::app
