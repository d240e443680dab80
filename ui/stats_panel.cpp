// The Stats panel: frames per second, per-stage milliseconds, closures.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "ui/panels.h"
#include "ui/plot_scale.h"

namespace microsnap::ui {

ImVec2 plotSize(float height) {
  return ImVec2(std::max(50.0f, ImGui::GetContentRegionAvail().x - 130.0f), height);
}

void statsPanel(const ViewSnapshot& s) {
  ImGui::SetNextWindowPos(ImVec2(540, 580), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(780, 300), ImGuiCond_FirstUseEver);
  ImGui::Begin("Stats");
  const float fps = s.framesPerSecond.empty() ? 0.0f : s.framesPerSecond.back();
  ImGui::Text(
      "%.1f frames/s   %zu nodes   %zu arcs   closures accepted %lld, refused by the "
      "guard %lld, implausible %lld",
      fps, s.liveNodes, s.arcCount, static_cast<long long>(s.closuresAccepted),
      static_cast<long long>(s.closuresRejected), static_cast<long long>(s.closuresImplausible));
  if (!s.framesPerSecond.empty()) {
    ImGui::PlotLines("frames/s", s.framesPerSecond.data(),
                     static_cast<int>(s.framesPerSecond.size()), 0, nullptr, 0.0f,
                     plotTop(s.framesPerSecond, 30.0f), plotSize(50));
  }
  static constexpr const char* kNames[] = {"decode ms",   "features ms",  "persistence ms",
                                           "matching ms", "insertion ms", "route ms"};
  std::vector<float> v(s.stageMs.size());
  for (int k = 0; k < 6; ++k) {
    for (std::size_t i = 0; i < s.stageMs.size(); ++i) {
      const StageMs& m = s.stageMs[i];
      const float all[] = {m.decode, m.features, m.persistence, m.matching, m.insertion, m.route};
      v[i] = all[k];
    }
    char overlay[32];
    std::snprintf(overlay, sizeof overlay, "%.2f", v.empty() ? 0.0f : v.back());
    ImGui::PlotLines(kNames[k], v.data(), static_cast<int>(v.size()), 0, overlay, 0.0f,
                     plotTop(v, 1.0f), plotSize(28));
  }
  ImGui::End();
}

}  // namespace microsnap::ui
