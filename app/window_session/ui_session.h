// The window's processing side: a source's stream items (a headless script's
// virtual camera, a recording, or a live stream) run through a StreamProcessor
// on a processing thread, paced by the UI's play/pause/step/speed/seek, and
// every frame becomes an immutable ui::ViewSnapshot handed to the window by a
// pointer swap.  The window can open another source and record the stream.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "app/simulation/script_items.h"
#include "app/pipeline/pipeline.h"
#include "app/stream/stream_processor.h"
#include "net/handoff_queue.h"
#include "ui/window.h"

namespace microsnap::app {

struct UiSource {
  std::string path;       // a script file or a recording folder (openItems)
  PipelineParams params;  // for a recording; a script brings its own
  TargetPlan targets;     // likewise
  double speed = 1.0;     // initial; 0 as fast as possible
  double start_s = 0;     // a recording's frames before this are not processed
  std::string cameraFile;  // a recording's camera from this file (replay --camera), not its own
  bool withoutGyro = false;  // a recording without its gyro (replay --no-gyro)
  std::string recordFolder;  // where the Record button's recordings go; empty: the working folder
  // A saved map the source starts on (--map; else a script's own `map` line),
  // again after every seek back (the map is rebuilt from the source's start).
  std::string map;
};

// The one way a window's processing runs: `session` on a std::jthread, the
// window (when `window` is set) on this, the main, thread.  When the window
// closes, or throws, the thread is stopped, which sets controls.quit (what
// every session watches), and joined.  Without a window the call returns once
// `session` has (0); else the window's exit code.
int runWindowOver(ui::SnapshotSlot& slot, ui::Controls& controls, const ui::WindowOptions* window,
                  const std::function<void()>& session);

// Opens the window on this (the main) thread and processes on another until
// the window closes or its scripted screenshot is taken.  Returns the
// window's exit code; throws what opening the source throws.
int runWithUi(const UiSource& source, const ui::WindowOptions& window);

// runWithUi's processing side without a window (the tests drive it): runs
// until controls.quit, publishing a snapshot per frame; `observe` (may be
// empty) sees every processed frame after its snapshot.  Throws what opening
// `source` throws.
void runSession(const UiSource& source, ui::SnapshotSlot& slot, ui::Controls& controls,
                const StreamProcessor::FrameHook& observe = {});

// Live: the window over a running stream, run by the same session as a
// script or a recording, its source the queue's items (QueueItems) and its
// processor the caller's (which keeps the run's counts).  Pausing stops
// taking frames (the queue then drops, and counts, what arrives); a live
// stream cannot seek or open another source.  `sourceLines()` (the receiver's
// counts) go in the Source panel; `stop` (a signal's flag; may be null) ends
// the session and closes the window.  runStreamSession is its processing side
// without a window (the tests drive it): until controls.quit (or `stop`), a
// snapshot per frame and, for a target request, at once one with the last
// frame's route to it, also after the stream has ended (controls.finished).
void runStreamSession(StreamProcessor& processor, net::HandoffQueue& queue, ui::SnapshotSlot& slot,
                      ui::Controls& controls, const std::string& sourceName,
                      const std::function<std::vector<std::string>()>& sourceLines,
                      const std::atomic<bool>* stop = nullptr);
int runStreamWithUi(StreamProcessor& processor, net::HandoffQueue& queue,
                    const std::string& sourceName,
                    const std::function<std::vector<std::string>()>& sourceLines,
                    const ui::WindowOptions& window, const std::atomic<bool>* stop = nullptr);

}  // namespace microsnap::app
