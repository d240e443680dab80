// What the window-session tests share: the script and recording they play, a fresh
// folder, a source's graph digest, and a session on its own thread as the window runs it.
#pragma once

#include <unistd.h>

#include <chrono>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "app/stream/item_source.h"
#include "app/stream/stream_processor.h"
#include "app/window_session/ui_session.h"

namespace microsnap::app::ui_session_test_support {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

inline const std::string kScript = std::string(MICROSNAP_TEST_SCRIPTS) + "/short-turn.msnap";
inline const std::string kEuroc = MICROSNAP_TEST_EUROC;

// Every item of a source through a StreamProcessor (with the source's own
// parameters, else `params`); returns the graph's digest.
inline std::string digestOf(ItemSource& items, StreamProcessor::FrameHook hook = {},
                            const PipelineParams& params = {}) {
  StreamProcessor p(items.params().value_or(params), {}, {}, {});
  if (hook) p.setFrameHook(std::move(hook));
  while (auto item = items.next()) {
    if (!p.consume(std::move(*item))) break;
  }
  return p.pipeline() ? graphDigest(p.pipeline()->stage().graph()) : "";
}

inline fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("microsnap-" + name + "-" +
                                                    std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A session on its own thread, as the window runs it, and what it reports.
class Session {
 public:
  explicit Session(const UiSource& source, bool paused = false) : source_(source) {
    controls.speed = 0;  // as fast as it goes
    controls.paused = paused;
    thread_ = std::thread([this] {
      try {
        runSession(source_, slot, controls, [this](const Pipeline& p, const PipelineFrame& f) {
          std::lock_guard lock(mutex_);
          frames_.push_back({f.index, f.t_ns, f.cameraToWorld, graphDigest(p.stage().graph())});
          if (onFrame) onFrame(f);
        });
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex_);
        error_ = e.what();
      }
    });
  }
  ~Session() {
    controls.quit = true;
    thread_.join();
  }

  struct Frame {
    graph::FrameIndex index;
    std::int64_t t_ns;
    cv::Matx33d cameraToWorld;
    std::string digest;
  };
  std::vector<Frame> frames() {
    std::lock_guard lock(mutex_);
    return frames_;
  }
  void clearFrames() {
    std::lock_guard lock(mutex_);
    frames_.clear();
  }
  // Waits (at most a minute) for `done`; false on timeout.
  template <typename F>
  bool waitUntil(F done) {
    const auto until = std::chrono::steady_clock::now() + 60s;
    while (!done()) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  }
  bool waitFinished() {
    return waitUntil([&] { return controls.finished.load(); });
  }

  ui::SnapshotSlot slot;
  ui::Controls controls;
  std::function<void(const PipelineFrame&)> onFrame;  // set before frames flow

 private:
  UiSource source_;
  std::mutex mutex_;
  std::vector<Frame> frames_;
  std::string error_;
  std::thread thread_;
};

inline UiSource scriptSource(const std::string& recordFolder = "") {
  UiSource s;
  s.path = kScript;
  s.recordFolder = recordFolder;
  return s;
}

}  // namespace microsnap::app::ui_session_test_support
