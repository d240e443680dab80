// What the UI asks of the processing thread: a target, pause/step/speed,
// stop, parameter changes.  Atomics, and a mutex held for one push or swap,
// so a click never waits for a frame to finish.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace microsnap::ui {

struct Controls {
  static constexpr int kNoRequest = -2;
  std::atomic<int> requestedTarget{kNoRequest};  // node id, -1 clears; taken by processing
  std::atomic<bool> paused{false};
  std::atomic<int> steps{0};       // frames to process while paused
  std::atomic<double> speed{1.0};  // replay/headless: times real time; 0 as fast as possible
  std::atomic<bool> quit{false};
  std::atomic<bool> finished{false};  // processing reached the end of its source

  // A parameter change by name and value (as --param takes them).
  void postSetting(std::string name, std::string value) {
    std::lock_guard lock(settingsMutex_);
    settings_.emplace_back(std::move(name), std::move(value));
  }
  std::vector<std::pair<std::string, std::string>> takeSettings() {
    std::lock_guard lock(settingsMutex_);
    return std::exchange(settings_, {});
  }

  // The processing thread takes a pending target request, if any.
  bool takeTarget(int& node) {
    const int t = requestedTarget.exchange(kNoRequest);
    if (t == kNoRequest) return false;
    node = t;
    return true;
  }

 private:
  std::mutex settingsMutex_;
  std::vector<std::pair<std::string, std::string>> settings_;
};

}  // namespace microsnap::ui
