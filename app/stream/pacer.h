// Source time against the wall clock: every mode that plays a source at its
// own pace (replay, the window, microsnap-send) waits here.  A frame at source
// time t is due once the pacer's clock, running at `speed` times the wall
// clock from the first frame, has reached t.  Speed and pause are read while
// waiting, so the window can change them mid-wait.
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>

namespace microsnap::app {

class Pacer {
 public:
  struct State {
    double speed = 1.0;  // times real time; 0 or less: as fast as the consumer goes
    bool paused = false;
  };
  // `state` is read on every turn of the wait; `takeStep` (may be empty)
  // grants one frame while paused.
  explicit Pacer(std::function<State()> state, std::function<bool()> takeStep = {})
      : state_(std::move(state)), takeStep_(std::move(takeStep)), last_(Clock::now()) {}
  // At a fixed speed, never paused.
  explicit Pacer(double speed) : Pacer([speed] { return State{speed, false}; }) {}

  // Waits until source time t_s is due: true then; false as soon as `stop`
  // holds (checked at least every 10 ms).
  bool waitFor(double t_s, const std::function<bool()>& stop = {}) {
    while (!stop || !stop()) {
      const auto now = Clock::now();
      const double dt = std::chrono::duration<double>(now - last_).count();
      last_ = now;
      const State s = state_();
      if (s.paused) {
        if (takeStep_ && takeStep_()) {
          clock_s_ = std::max(clock_s_, t_s);
          return true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        continue;
      }
      if (s.speed <= 0 || !started_) {
        started_ = true;
        clock_s_ = t_s;
        return true;
      }
      clock_s_ += dt * s.speed;
      if (clock_s_ >= t_s) return true;
      std::this_thread::sleep_for(
          std::chrono::duration<double>(std::min(0.005, (t_s - clock_s_) / s.speed)));
    }
    return false;
  }

  // Frames were taken unpaced (a seek catching up): the clock starts again at the next.
  void resync() { started_ = false; }

 private:
  using Clock = std::chrono::steady_clock;
  std::function<State()> state_;
  std::function<bool()> takeStep_;
  Clock::time_point last_;
  double clock_s_ = 0;
  bool started_ = false;
};

}  // namespace microsnap::app
