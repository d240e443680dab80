// Which hello a stream's items are mapped under: one rule, kept by the
// processing (StreamProcessor) and by every recording of the stream, so a
// recording's camera is always the map's.
//   - The first usable hello sets the camera; an unusable one (a camera or
//     rate no device has) is refused, and the items after it wait for a
//     usable one.
//   - A later hello of the same session changes nothing: the first holds.
//   - A new session (the receiver followed a new sender after the previous
//     one fell silent) with the same camera continues.  With another camera
//     it starts anew while nothing is mapped yet (a forged hello before the
//     real sender costs nothing); once frames are mapped they keep their
//     camera, and the new session's frames and gyro are kept out.
#pragma once

#include <optional>
#include <string>

#include "net/stream.h"

namespace microsnap::app {

// Why a hello's camera or rates cannot be mapped ("camera: fx must be ..."),
// or empty when they can: the checks the pipeline makes when it is built.
std::string helloProblem(const net::Hello& h);

class SessionRule {
 public:
  enum class Hello {
    Start,        // the first usable hello: its camera is in force
    Restart,      // a new session's other camera, before anything was mapped: start anew
    Continue,     // a new session with the same camera: the map goes on
    OtherCamera,  // a new session's other camera, after frames were mapped: kept out
    Ignored,      // the same session's hello again, or changed: the first holds
    Refused,      // unusable; see why (a new session's items are kept out, as another camera's)
  };
  struct Decision {
    Hello verdict;
    std::string why;  // the refusal's cause, for Refused
  };
  // Takes a hello.  `mapped`: whether the taker has mapped (or recorded) a
  // frame under the camera in force.
  Decision onHello(const net::HelloItem& item, bool mapped);

  // Whether the frames and gyro that come now are taken: there is a camera
  // and the current session has it.
  enum class Item { Take, BeforeHello, OtherCamera };
  [[nodiscard]] Item item() const {
    if (!hello_) return Item::BeforeHello;
    return keptOut_ ? Item::OtherCamera : Item::Take;
  }
  // The hello in force (the camera everything is mapped in).
  [[nodiscard]] const std::optional<net::Hello>& hello() const { return hello_; }

 private:
  std::optional<net::Hello> hello_;
  bool keptOut_ = false;  // the current session is not the camera in force's
};

}  // namespace microsnap::app
