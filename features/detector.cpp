#include "detector.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>

namespace microsnap::features {

int filterSize(int octave, int layer) {
  const int first = 9 + 6 * ((1 << octave) - 1);
  return first + layer * (6 << octave);
}

namespace {

// Where a filter of half-width `half` fits inside [0, extent) on a grid of
// positions j * step: j in [lo, hi].  Empty when lo > hi.
struct Span {
  int lo, hi;
};
Span validSpan(int extent, int half, int step) {
  return {(half + step - 1) / step, (extent - 1 - half) >= 0 ? (extent - 1 - half) / step : -1};
}

// Offset of the maximum of the quadratic through the 3x3x3 neighbourhood
// (Brown and Lowe 2002).  n(layer, row, col) with each index in {0, 1, 2}.
// Returns false when the fit is degenerate or the maximum lies outside it.
template <typename Neighbour>
bool interpolateMaximum(const Neighbour& n, std::array<float, 3>& offset, float& value) {
  const float v = n(1, 1, 1);
  const float gx = 0.5f * (n(1, 1, 2) - n(1, 1, 0));
  const float gy = 0.5f * (n(1, 2, 1) - n(1, 0, 1));
  const float gs = 0.5f * (n(2, 1, 1) - n(0, 1, 1));
  const float hxx = n(1, 1, 2) + n(1, 1, 0) - 2.0f * v;
  const float hyy = n(1, 2, 1) + n(1, 0, 1) - 2.0f * v;
  const float hss = n(2, 1, 1) + n(0, 1, 1) - 2.0f * v;
  const float hxy = 0.25f * (n(1, 2, 2) - n(1, 2, 0) - n(1, 0, 2) + n(1, 0, 0));
  const float hxs = 0.25f * (n(2, 1, 2) - n(2, 1, 0) - n(0, 1, 2) + n(0, 1, 0));
  const float hys = 0.25f * (n(2, 2, 1) - n(2, 0, 1) - n(0, 2, 1) + n(0, 0, 1));
  // Solve H * offset = -g by Cramer's rule (H symmetric).
  const double a = hxx, b = hxy, c = hxs, d = hyy, e = hys, f = hss;
  const double det = a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c);
  if (!(std::abs(det) > 1e-12)) return false;
  const double rx = -gx, ry = -gy, rs = -gs;
  const double ox = (rx * (d * f - e * e) - b * (ry * f - e * rs) + c * (ry * e - d * rs)) / det;
  const double oy = (a * (ry * f - e * rs) - rx * (b * f - e * c) + c * (b * rs - ry * c)) / det;
  const double os = (a * (d * rs - ry * e) - b * (b * rs - ry * c) + rx * (b * e - d * c)) / det;
  if (!(std::abs(ox) <= 1.0 && std::abs(oy) <= 1.0 && std::abs(os) <= 1.0)) return false;
  offset = {static_cast<float>(ox), static_cast<float>(oy), static_cast<float>(os)};
  value = v + 0.5f * (gx * offset[0] + gy * offset[1] + gs * offset[2]);
  return true;
}

// The three layers (below, here, above) of three rows (r - 1, r, r + 1) around
// a row of candidate maxima.
using Neighbourhood = std::array<std::array<const float*, 3>, 3>;

bool isStrictMaximum(const Neighbourhood& n, int c) {
  const float v = n[1][1][c];
  for (int layer = 0; layer < 3; ++layer) {
    for (int row = 0; row < 3; ++row) {
      const float* q = n[layer][row] + c - 1;
      for (int dc = 0; dc < 3; ++dc) {
        if ((layer != 1 || row != 1 || dc != 1) && !(v > q[dc])) return false;
      }
    }
  }
  return true;
}

// Calls visit(c) for every c in [c0, c1] where row[c] exceeds the threshold
// and both its row neighbours.  The first pass is a vectorisable byte mask;
// the second skips eight zero bytes at a time, since candidates are rare.
template <typename Visit>
void forEachRowCandidate(const float* row, int c0, int c1, float threshold,
                         std::vector<std::uint8_t>& scratch, Visit visit) {
  if (c1 < c0) return;
  scratch.resize(static_cast<std::size_t>(c1) + 1);
  std::uint8_t* cand = scratch.data();
  for (int c = c0; c <= c1; ++c) {
    const float v = row[c];
    cand[c] = static_cast<std::uint8_t>((v > threshold) & (v > row[c - 1]) & (v > row[c + 1]));
  }
  for (int word = c0; word <= c1; word += 8) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, cand + word, static_cast<std::size_t>(std::min(8, c1 + 1 - word)));
    for (; bits != 0; bits &= bits - 1) visit(word + std::countr_zero(bits) / 8);
  }
}

}  // namespace

void FastHessianDetector::detect(const IntegralImage& integral, const DetectorSettings& settings,
                                 std::vector<cv::KeyPoint>& keypoints) {
  keypoints.clear();
  for (int octave = 0; octave < settings.nOctaves; ++octave) {
    detectOctave(integral, settings, octave, keypoints);
  }
}

void FastHessianDetector::detectOctave(const IntegralImage& integral,
                                       const DetectorSettings& settings, int octave,
                                       std::vector<cv::KeyPoint>& keypoints) {
  const int layers = settings.nOctaveLayers + 2;
  const int step = settings.initSampleStep << octave;
  const int width = integral.cols();
  const int height = integral.rows();
  const int gridCols = (width - 1) / step + 1;

  table_.assign(integral, step);
  std::vector<HessianFilter> filters;
  std::vector<RowKernel> kernels;
  std::vector<Span> cols, rows;
  for (int l = 0; l < layers; ++l) {
    filters.push_back(HessianFilter::ofSize(filterSize(octave, l)));
    kernels.push_back(RowKernel::of(filters.back(), table_));
    cols.push_back(validSpan(width, filters.back().half(), step));
    rows.push_back(validSpan(height, filters.back().half(), step));
  }
  // The largest filter must leave at least a 3x3 block of positions.
  if (cols.back().hi - cols.back().lo < 2 || rows.back().hi - rows.back().lo < 2) return;

  rows_.assign(static_cast<std::size_t>(layers) * 3 * gridCols, 0.0f);
  auto row = [&](int layer, int gridRow) {
    return rows_.data() + (static_cast<std::size_t>(layer) * 3 + gridRow % 3) * gridCols;
  };
  auto computeRow = [&](int gridRow) {
    for (int l = 0; l < layers; ++l) {
      float* out = row(l, gridRow);
      if (gridRow < rows[l].lo || gridRow > rows[l].hi) continue;  // never read there
      hessianDeterminantRow(table_.at(gridRow * step, 0), kernels[l], cols[l].lo, cols[l].hi + 1,
                            out);
    }
  };

  const float threshold = settings.hessianThreshold;
  const int sizeStep = 6 << octave;
  // Rows are computed once each and kept three at a time; maxima of row r are
  // looked for as soon as row r + 1 exists.
  computeRow(rows[0].lo);
  computeRow(rows[0].lo + 1);
  for (int r = rows[0].lo + 1; r + 1 <= rows[0].hi; ++r) {
    computeRow(r + 1);
    for (int m = 1; m + 1 < layers; ++m) {
      // Every neighbour, in the layer above (the largest filter) too, must be valid.
      if (r - 1 < rows[m + 1].lo || r + 1 > rows[m + 1].hi) continue;
      const Neighbourhood hood = {{{row(m - 1, r - 1), row(m - 1, r), row(m - 1, r + 1)},
                                   {row(m, r - 1), row(m, r), row(m, r + 1)},
                                   {row(m + 1, r - 1), row(m + 1, r), row(m + 1, r + 1)}}};
      const int c0 = cols[m + 1].lo + 1;
      const int c1 = cols[m + 1].hi - 1;
      forEachRowCandidate(hood[1][1], c0, c1, threshold, candidates_, [&](int c) {
        if (!isStrictMaximum(hood, c)) return;
        auto at = [&](int layer, int dr, int dc) { return hood[layer][dr][c - 1 + dc]; };
        std::array<float, 3> offset{};
        float value = 0.0f;
        if (!interpolateMaximum(at, offset, value)) return;
        const HessianResponse h =
            hessianAt(integral.data(), integral.stride(), c * step, r * step, filters[m]);
        const float x = (static_cast<float>(c) + offset[0]) * static_cast<float>(step);
        const float y = (static_cast<float>(r) + offset[1]) * static_cast<float>(step);
        const float size = static_cast<float>(filters[m].size) + offset[2] * sizeStep;
        keypoints.emplace_back(x, y, size, -1.0f, value, octave, h.trace() > 0.0f ? 1 : -1);
      });
    }
  }
}

}  // namespace microsnap::features
