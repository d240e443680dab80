// The window's processing side: a source (a headless script's virtual camera
// or a recording) runs through the shared Pipeline on a processing thread,
// paced by the UI's play/pause/step/speed, and every frame becomes an
// immutable ui::ViewSnapshot handed to the window by a pointer swap.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "app/pipeline.h"
#include "app/stream_processor.h"
#include "net/handoff_queue.h"
#include "ui/window.h"

namespace microsnap::app {

struct UiSource {
  enum class Kind { Script, Replay };
  Kind kind = Kind::Script;
  std::string path;  // script file or recording folder
  PipelineParams params;
  TargetChoice target;
  double speed = 1.0;  // initial; 0 as fast as possible
};

// Opens the window on this (the main) thread and processes on another until
// the window closes or its scripted screenshot is taken.  Returns the
// window's exit code; throws what opening the source throws.
int runWithUi(const UiSource& source, const ui::WindowOptions& window);

// Live: the window over a running stream.  A processing thread takes the
// queue's items through `processor` (pausing stops taking them: the queue then
// drops, and counts, what arrives) and publishes a snapshot per frame, with
// `sourceLines()` (the receiver's counts) in the Source panel.
int runStreamWithUi(StreamProcessor& processor, net::HandoffQueue& queue,
                    const std::string& sourceName,
                    const std::function<std::vector<std::string>()>& sourceLines,
                    const ui::WindowOptions& window);

// The window options of `--screenshot FILE --after-frames N --click-bearing AZ,EL
// --state FILE` (and their names, for Options).
extern const std::vector<std::string> kUiOptionNames;
ui::WindowOptions windowOptionsFrom(const class Options& o);

}  // namespace microsnap::app
