// The Camera panel: the frame with its features drawn by state, the frame's
// counts.
#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "ui/panels.h"

namespace microsnap::ui {

FrameTexture::~FrameTexture() {
  if (id_ != 0) glDeleteTextures(1, &id_);
}

void FrameTexture::upload(const cv::Mat& gray, bool nearest) {
  if (gray.empty()) return;
  cv::Mat rgba;
  cv::cvtColor(gray, rgba, cv::COLOR_GRAY2RGBA);
  if (id_ == 0) glGenTextures(1, &id_);
  glBindTexture(GL_TEXTURE_2D, id_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, nearest ? GL_NEAREST : GL_LINEAR);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, rgba.cols, rgba.rows, 0, GL_RGBA, GL_UNSIGNED_BYTE,
               rgba.data);
  width_ = rgba.cols;
  height_ = rgba.rows;
}

ImU32 colourOf(FeatureState s) {
  switch (s) {
    case FeatureState::Raw:
      return IM_COL32(150, 150, 150, 160);
    case FeatureState::Persistent:
      return IM_COL32(200, 120, 255, 230);
    case FeatureState::Continued:
      return IM_COL32(80, 200, 255, 255);
    case FeatureState::Refound:
      return IM_COL32(255, 200, 40, 255);
    case FeatureState::New:
      return IM_COL32(90, 255, 120, 255);
  }
  return IM_COL32_WHITE;
}

void cameraPanel(const ViewSnapshot& s, FrameTexture& tex) {
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(520, 470), ImGuiCond_FirstUseEver);
  ImGui::Begin("Camera");
  if (tex.width() > 0) {
    const float avail = ImGui::GetContentRegionAvail().x;
    const float scale = avail / static_cast<float>(tex.width());
    const ImVec2 size(avail, static_cast<float>(tex.height()) * scale);
    const ImVec2 p = ImGui::GetCursorScreenPos();
    ImGui::Image(tex.id(), size);
    ImDrawList* dl = ImGui::GetWindowDrawList();
    for (const FeatureView& f : s.features) {
      const ImVec2 c(p.x + f.x * scale, p.y + f.y * scale);
      const float r = std::max(2.0f, 1.2f * f.size * scale);
      dl->AddCircle(c, r, colourOf(f.state), 12, f.state == FeatureState::Raw ? 1.0f : 2.0f);
    }
  }
  ImGui::Text("frame %lld  t %.2f s  raw %d  persistent %d  considered %d",
              static_cast<long long>(s.frame), s.t_s, s.raw, s.persistent, s.considered);
  ImGui::TextColored(ImVec4(0.35f, 1, 0.47f, 1), "new %d", s.added);
  ImGui::SameLine();
  ImGui::TextColored(ImVec4(0.31f, 0.78f, 1, 1), "continued %d", s.continued);
  ImGui::SameLine();
  ImGui::TextColored(ImVec4(1, 0.78f, 0.16f, 1), "re-found %d", s.refound);
  if (s.gyroGap) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "gyro gap");
  }
  ImGui::End();
}

}  // namespace microsnap::ui
