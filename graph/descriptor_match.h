// Matching one feature against the graph's nodes by descriptor (thesis 4.2):
// the few closest candidates, and the verdict the microsnapshot stage takes
// from them (the best under matchDistance, the ratio test against another
// place, the duplicates at the best one's place).
//
// Two ways to the same verdict.  The plain scan computes every candidate's
// whole distance.  The bounded scan leaves a candidate out when a lower bound
// of its distance shows it cannot change the verdict: a distance^2 at or
// beyond MatchRule::irrelevantFrom() never does (descriptor_match.cpp works
// it through), nor one beyond the closest few's last.  The bound is the sum
// over the first kHead dimensions; graph/match_index.h keeps those of the
// nodes near each bearing side by side.  The whole distance is computed, as
// the plain scan computes it, only for the few candidates the bound does not
// rule out, and they are ranked by (distance, place in the plain scan's
// order), so the order they are visited in does not matter.  Same
// candidates, same order, same verdicts (tests/graph/descriptor_match_test.cpp).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "graph/view_graph.h"

namespace microsnap::graph {

struct MatchRule {
  float maxD2 = 0.09f;         // matchDistance^2: the best must be closer
  double ratio2 = 0.64;        // matchRatio^2: and beat the first other place's by it
  double samePlace_deg = 0.3;  // candidates this close to the best are its place
  // The distance^2 from which on a candidate changes no verdict:
  // maxD2 / min(1, ratio2), rounded up; infinite when ratio2 is not positive
  // (then every candidate counts).
  [[nodiscard]] float irrelevantFrom() const;
};

// The closest few candidates by descriptor, closest first.  Fed by either
// consider() (the plain scan: of equal distances the one considered first
// comes first) or considerKeyed() (of equal distances the lower key first;
// keys are unique), not both.
class ClosestCandidates {
 public:
  static constexpr std::size_t kKept = 8;
  struct Entry {
    float d2;
    int id;
    std::int64_t key;
  };
  void consider(float d2, int id) {
    if (kept_ == kKept && !(d2 < top_[kKept - 1].d2)) return;
    std::size_t k = std::min(kept_, kKept - 1);
    while (k > 0 && d2 < top_[k - 1].d2) {
      top_[k] = top_[k - 1];
      --k;
    }
    top_[k] = {d2, id, 0};
    kept_ = std::min(kept_ + 1, kKept);
  }
  void considerKeyed(float d2, std::int64_t key, int id) {
    auto before = [&](const Entry& e) { return d2 < e.d2 || (d2 == e.d2 && key < e.key); };
    if (kept_ == kKept && !before(top_[kKept - 1])) return;
    std::size_t k = std::min(kept_, kKept - 1);
    while (k > 0 && before(top_[k - 1])) {
      top_[k] = top_[k - 1];
      --k;
    }
    top_[k] = {d2, id, key};
    kept_ = std::min(kept_ + 1, kKept);
  }
  // A distance^2 beyond this cannot enter (nor one equal to it, for consider()).
  [[nodiscard]] float last() const {
    return kept_ == kKept ? top_[kKept - 1].d2 : std::numeric_limits<float>::infinity();
  }
  [[nodiscard]] std::span<const Entry> entries() const { return {top_.data(), kept_}; }

 private:
  std::array<Entry, kKept> top_{};
  std::size_t kept_ = 0;
};

// The sum of the squared differences over the first kHead dimensions, scaled
// down below any rounding, is at most distanceSquared() (descriptor_match.cpp).
inline constexpr int kHead = 32;
inline constexpr float kLowerBoundScale = 1.0f - 1.0f / 4096.0f;
// Whether a candidate with this lower bound of its distance^2 can change
// nothing: at or beyond `bound` (MatchRule::irrelevantFrom()), or beyond the
// closest few's last.  False for NaN.
inline bool ruledOut(float lowerBound, float bound, const ClosestCandidates& c) {
  return lowerBound >= bound || lowerBound > c.last();
}

struct MatchVerdict {
  int node = -1;               // -1: none close enough, or another place as close (ambiguous)
  std::vector<int> samePlace;  // other candidates under maxD2 at the best one's place
  friend bool operator==(const MatchVerdict&, const MatchVerdict&) = default;
};
MatchVerdict decide(const ViewGraph& g, const ClosestCandidates& c, const MatchRule& rule);

// The plain scan's step: node `id`, unless claimed, merged, inactive or of the
// other Laplacian sign, with its whole distance to `q`.
void considerPlain(const ViewGraph& g, const Descriptor& q, int laplacian, int id,
                   const std::vector<char>& claimed, ClosestCandidates& c);
// The bounded scan's step for a node by id: the same, except that a node is
// left out whose distance^2 is at least `bound` (MatchRule::irrelevantFrom(),
// finite) or beyond the closest few's last; `key` is its place in the plain
// scan's order.
void considerBounded(const ViewGraph& g, const Descriptor& q, int laplacian, int id,
                     std::int64_t key, const std::vector<char>& claimed, float bound,
                     ClosestCandidates& c);

}  // namespace microsnap::graph
