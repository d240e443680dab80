// When the window draws.  Drawing costs CPU wherever there is no GPU (Mesa's
// llvmpipe rasterises on the same cores the processing runs on, and the X
// server copies each frame), so the window does not redraw just because it
// can:
//   - after input (mouse, keys, scroll, resize) it draws at once, and a few
//     frames more, at up to 60 Hz, so hovering and dragging feel immediate;
//   - a new snapshot alone is drawn when the window has been idle long enough
//     that drawing takes at most `kDrawShare` of its time (60 Hz with a GPU,
//     where a frame costs a millisecond or two; about 8 Hz on llvmpipe, where
//     it costs 40 ms);
//   - with nothing new it still draws twice a second (status messages).
// Pure arithmetic on times, so it is tested without a window.
#pragma once

#include <algorithm>

namespace microsnap::ui {

class RedrawPacer {
 public:
  static constexpr double kMinInterval_s = 1.0 / 60.0;
  static constexpr double kIdleInterval_s = 0.5;
  static constexpr int kFramesAfterInput = 3;  // ImGui settles hover and clicks over frames
  static constexpr double kDrawShare = 1.0 / 3.0;

  // Input arrived (a GLFW callback saw it).
  void input() { afterInput_ = kFramesAfterInput; }

  // Whether to draw now, `newSnapshot` saying whether the slot holds one not yet drawn.
  bool due(double now_s, bool newSnapshot) const {
    const double since = now_s - lastDraw_s_;
    if (afterInput_ > 0) return since >= kMinInterval_s;
    if (newSnapshot) return since >= snapshotInterval_s();
    return since >= kIdleInterval_s;
  }

  // How long the window may sleep waiting for input before due() can next turn true.
  double wait_s(double now_s, bool newSnapshot) const {
    const double interval = afterInput_ > 0 ? kMinInterval_s
                            : newSnapshot   ? snapshotInterval_s()
                                            : kIdleInterval_s;
    return std::clamp(lastDraw_s_ + interval - now_s, 0.0, kIdleInterval_s);
  }

  // A frame was drawn at `start_s`, taking `cost_s` (building, rasterising, presenting).
  void drawn(double start_s, double cost_s) {
    lastDraw_s_ = start_s;
    cost_s_ = cost_s_ < 0 ? cost_s : 0.8 * cost_s_ + 0.2 * cost_s;  // a spike does not stall it
    if (afterInput_ > 0) --afterInput_;
  }

  // The interval between frames drawn for new snapshots alone.
  double snapshotInterval_s() const {
    return std::max(kMinInterval_s, std::max(cost_s_, 0.0) / kDrawShare);
  }

 private:
  double lastDraw_s_ = -1e9;
  double cost_s_ = -1;  // smoothed; -1 before the first frame
  int afterInput_ = 0;
};

}  // namespace microsnap::ui
