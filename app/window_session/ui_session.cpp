#include "app/window_session/ui_session.h"

#include <chrono>
#include <cmath>
#include <ctime>
#include <deque>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <stop_token>
#include <thread>

#include "app/simulation/experiment.h"
#include "app/stream/pacer.h"
#include "app/window_session/snapshot_builder.h"
#include "app/window_session/window_recording.h"
#include "graph/orientation_tracker.h"

namespace microsnap::app {

namespace {

using Clock = std::chrono::steady_clock;

// The last processed frame routed again to the target just set, published
// at once (a click needs no further frame).
void publishRerouted(StreamProcessor& processor, SnapshotBuilder& builder, ui::SnapshotSlot& slot) {
  if (const PipelineFrame* f = processor.reroute()) {
    if (auto s = builder.rerouted(*f)) slot.publish(std::move(s));
  }
}

// A script or a recording in the window: its items through one
// StreamProcessor, paced by a Pacer on the window's controls; another source can be opened, and a
// seek replays the source from its start as fast as it can up to the chosen
// frame (so the map there is the one playing through would have made).
class Session {
 public:
  Session(const UiSource& initial, ui::SnapshotSlot& slot, ui::Controls& c,
          StreamProcessor::FrameHook observe)
      : initial_(initial),
        slot_(slot),
        c_(c),
        observe_(std::move(observe)),
        recording_(c, initial.recordFolder) {}

  void run() {
    open(initial_.path, true);
    std::optional<net::StreamItem> pending;
    bool ended = false;
    while (!c_.quit) {
      recording_.poll(*processor_);
      if (std::string path; c_.takeOpen(path)) {
        try {
          open(path, false);
          pending.reset();
          ended = false;
        } catch (const std::exception& e) {
          recording_.say("cannot open " + path + ": " + e.what(), true);
        }
      }
      if (const double to = c_.seekTo.exchange(-1); to >= 0) {
        seek(to, pending);
        ended = false;
      }
      retarget();
      if (ended) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      if (!pending) pending = items_->next();
      if (!pending) {
        ended = true;
        c_.finished = true;
        continue;
      }
      if (const auto* f = std::get_if<net::FrameItem>(&*pending)) {
        const bool catchingUp = items_->position() <= catchUpTo_;
        if (catchingUp) pacer_->resync();
        if (!catchingUp && !pacer_->waitFor(items_->secondsOf(f->capture_ns), [&] {
              return c_.quit || c_.sourceRequest() || recording_.changeWanted() ||
                     c_.targetRequested();
            })) {
          continue;  // quit, or a request to take first; the frame waits
        }
      }
      applySettings();
      recording_.take(*processor_, *pending);
      processor_->consume(std::move(*pending));
      pending.reset();
      recording_.canRecord(processor_->hello().has_value());
    }
  }

 private:
  void open(const std::string& path, bool first) {
    // Throws before anything changes: a bad path leaves the current source playing.
    std::unique_ptr<ItemSource> items = openItems(path, first ? initial_.start_s : 0);
    recording_.stop("recording stopped by opening another source:");
    params_ = items->params().value_or(initial_.params);
    targets_ = items->targets().value_or(first ? initial_.targets : TargetPlan{});
    items_ = std::move(items);
    restart();
    if (!first) recording_.say("opened " + path, false);
    c_.finished = false;
  }

  // A fresh map on the source, from its start.
  void restart() {
    items_->rewind();
    processor_ = std::make_unique<StreamProcessor>(
        params_, targets_, StreamProcessor::LineSink{},
        [this](const std::string& w) { recording_.say(w, true); });
    builder_.reset(items_->name());
    pacer_ = std::make_unique<Pacer>(
        [this] {
          return Pacer::State{c_.speed, c_.paused};
        },
        [this] {
          if (c_.steps <= 0) return false;
          --c_.steps;
          return true;
        });
    recording_.restarted();
    catchUpTo_ = 0;
    processor_->setFrameHook([this](const Pipeline& p, const PipelineFrame& f) {
      recording_.frameDone(f);
      std::vector<std::string> lines = {std::to_string(items_->position()) + " of " +
                                        std::to_string(items_->frames()) + " frames"};
      for (std::string& l : items_->status()) lines.push_back(std::move(l));
      const double progress =
          static_cast<double>(items_->position()) / std::max<double>(1, items_->frames());
      auto s = builder_.build(p, f, f.image, items_->secondsOf(f.t_ns), progress, lines,
                              items_->truthAt(f.t_ns));
      s->sourceFrames = items_->frames();
      s->sourcePosition = items_->position();
      slot_.publish(std::move(s));
      if (observe_) observe_(p, f);
    });
  }

  // To frame index round(to * frames): the frames up to it are processed unpaced.
  void seek(double to, std::optional<net::StreamItem>& pending) {
    const std::size_t frames = items_->frames();
    const auto k = static_cast<std::size_t>(std::llround(to * static_cast<double>(frames)));
    recording_.stop("recording stopped by the seek:");
    c_.finished = false;
    if (k + 1 < items_->position()) {
      pending.reset();
      restart();
    }
    catchUpTo_ = k + 1;
  }

  // A target the user picked: set at once, and the last frame's route to it
  // published at once, whether the source plays, is paused or has ended.
  void retarget() {
    int node = -1;
    if (!c_.takeTarget(node)) return;
    processor_->requestTarget(node);
    targets_ = TargetPlan::node(node);  // a seek's rebuild keeps the user's target
    publishRerouted(*processor_, builder_, slot_);
  }

  void applySettings() {
    for (const auto& [name, value] : c_.takeSettings()) {
      try {
        processor_->setStageParam(name, value);
        params_.stage.set(name, value);  // a seek's rebuild keeps the user's settings
      } catch (const std::invalid_argument& e) {
        builder_.settingsError = e.what();
      }
    }
  }

  const UiSource& initial_;
  ui::SnapshotSlot& slot_;
  ui::Controls& c_;
  StreamProcessor::FrameHook observe_;
  WindowRecording recording_;
  PipelineParams params_;
  TargetPlan targets_;
  std::unique_ptr<ItemSource> items_;
  std::unique_ptr<StreamProcessor> processor_;
  SnapshotBuilder builder_{""};
  std::unique_ptr<Pacer> pacer_;
  std::size_t catchUpTo_ = 0;  // frames up to this position (1-based) are processed unpaced
};

}  // namespace

void runStreamSession(StreamProcessor& processor, net::HandoffQueue& queue, ui::SnapshotSlot& slot,
                      ui::Controls& controls, const std::string& sourceName,
                      const std::function<std::vector<std::string>()>& sourceLines,
                      const std::atomic<bool>* stop) {
  SnapshotBuilder builder(sourceName);
  bool frameDone = false;
  std::optional<WindowRecording> recording;
  recording.emplace(controls, "");
  processor.setFrameHook([&](const Pipeline& p, const PipelineFrame& f) {
    recording->frameDone(f);
    const double t_s =
        processor.hello() ? 1e-9 * static_cast<double>(f.t_ns - processor.hello()->origin_ns) : 0;
    slot.publish(builder.build(p, f, f.image, t_s, -1, sourceLines()));
    frameDone = true;
  });
  bool ended = false;  // the sender's bye: the map stays, and clicks still route in it
  while (!controls.quit && !(stop && *stop)) {
    if (int node = -1; controls.takeTarget(node)) {
      processor.requestTarget(node);
      publishRerouted(processor, builder, slot);
    }
    for (const auto& [name, value] : controls.takeSettings()) {
      try {
        processor.setStageParam(name, value);
      } catch (const std::invalid_argument& e) {
        builder.settingsError = e.what();
      }
    }
    if (recording) recording->poll(processor);
    if (ended || (controls.paused && controls.steps <= 0)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    // A short wait: a click while no frame comes is taken within it.
    auto item = queue.pop(std::chrono::milliseconds(20));
    if (!item) continue;
    frameDone = false;
    recording->take(processor, *item);
    if (!processor.consume(std::move(*item))) {
      ended = true;
      recording.reset();  // closes a recording still running
      controls.finished = true;
      continue;
    }
    recording->canRecord(processor.hello().has_value());
    if (frameDone && controls.paused && controls.steps > 0) --controls.steps;
  }
  recording.reset();
  controls.finished = true;
  if (stop && *stop) controls.quit = true;  // Ctrl-C: the window closes too
  processor.setFrameHook({});
}

namespace {

// The window on this (the main) thread and `session` on a processing thread,
// a std::jthread: when the window closes, or throws, the thread is stopped,
// which sets controls.quit (what every session watches), and joined.
int runWindowOver(ui::SnapshotSlot& slot, ui::Controls& controls, const ui::WindowOptions& window,
                  const std::function<void()>& session) {
  std::jthread processing([&](std::stop_token stop) {
    const std::stop_callback quit(stop, [&] { controls.quit = true; });
    session();
  });
  return ui::runWindow(slot, controls, window);
}

}  // namespace

int runStreamWithUi(StreamProcessor& processor, net::HandoffQueue& queue,
                    const std::string& sourceName,
                    const std::function<std::vector<std::string>()>& sourceLines,
                    const ui::WindowOptions& window, const std::atomic<bool>* stop) {
  ui::SnapshotSlot slot;
  ui::Controls controls;
  return runWindowOver(slot, controls, window, [&] {
    runStreamSession(processor, queue, slot, controls, sourceName, sourceLines, stop);
  });
}

void runSession(const UiSource& source, ui::SnapshotSlot& slot, ui::Controls& controls,
                const StreamProcessor::FrameHook& observe) {
  Session(source, slot, controls, observe).run();
}

int runWithUi(const UiSource& source, const ui::WindowOptions& window) {
  ui::SnapshotSlot slot;
  ui::Controls controls;
  controls.speed = source.speed;
  std::string error;
  const int code = runWindowOver(slot, controls, window, [&] {
    try {
      runSession(source, slot, controls);
    } catch (const std::exception& e) {
      error = e.what();
      controls.quit = true;
    }
    controls.finished = true;
  });
  if (!error.empty()) throw std::runtime_error(error);
  return code;
}

}  // namespace microsnap::app
