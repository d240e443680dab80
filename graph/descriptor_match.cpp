#include "graph/descriptor_match.h"

#include <cmath>

namespace microsnap::graph {

// kLowerBoundScale: float sums of up to 64 non-negative terms are within
// 64 * 2^-24 (4e-6) of their exact sums, relative, whatever their order;
// the head's terms are some of the whole's, and the scale takes 2.4e-4 off.

// Why a candidate at or beyond this changes no verdict.  The closest few
// (ClosestCandidates) of all candidates, in the order considered, and of only
// those below B = irrelevantFrom(), agree on their entries below B, in the
// same order: both are the first entries of one stable sort by distance.  So
// the best is the same, or both lists start at or beyond B >= maxD2 and there
// is no match.  decide() walks the list from the best until the first entry
// at another place (the "second"), gathering those under maxD2 at the best's
// place: where that walk ends below B it sees the same entries in both lists.
// Where it goes on into entries at or beyond B, none of them is under maxD2,
// and a second found there passes the ratio test just as no second does:
// ratio2 * second >= ratio2 * B >= maxD2 > best.
float MatchRule::irrelevantFrom() const {
  constexpr float inf = std::numeric_limits<float>::infinity();
  if (!(ratio2 > 0.0) || !(maxD2 < inf)) return inf;
  float b = static_cast<float>(static_cast<double>(maxD2) / std::min(1.0, ratio2));
  // Up to the float from which on the ratio test's own arithmetic (double) holds.
  while (b < maxD2 || ratio2 * static_cast<double>(b) < static_cast<double>(maxD2)) {
    b = std::nextafter(b, inf);
  }
  return b;
}

MatchVerdict decide(const ViewGraph& g, const ClosestCandidates& c, const MatchRule& rule) {
  const std::span<const ClosestCandidates::Entry> top = c.entries();
  if (top.empty() || !(top[0].d2 < rule.maxD2)) return {};
  const int bestId = top[0].id;
  // The ratio test asks whether another place looks as alike; a candidate at
  // the best one's own place (within samePlace_deg) is the same point seen
  // again as a new node before (a duplicate), not a rival.
  const features::Bearing& bestAt = g.bearing(g.nodeFromId(bestId));
  float second = std::numeric_limits<float>::infinity();
  std::vector<int> samePlace;
  for (std::size_t k = 1; k < top.size(); ++k) {
    if (bearingDistance_deg(g.bearing(g.nodeFromId(top[k].id)), bestAt) > rule.samePlace_deg) {
      second = top[k].d2;
      break;
    }
    if (top[k].d2 < rule.maxD2) samePlace.push_back(top[k].id);
  }
  if (std::isfinite(second) && top[0].d2 > rule.ratio2 * second) return {};  // ambiguous
  return {bestId, samePlace};
}

void considerPlain(const ViewGraph& g, const Descriptor& q, int laplacian, int id,
                   const std::vector<char>& claimed, ClosestCandidates& c) {
  if (claimed[id]) return;
  const Node n = g.nodeFromId(id);
  if (g.merged(n) || !g.active(n) || g.laplacian(n) != laplacian) return;
  c.consider(distanceSquared(q, g.descriptor(n)), id);
}

void considerBounded(const ViewGraph& g, const Descriptor& q, int laplacian, int id,
                     std::int64_t key, const std::vector<char>& claimed, float bound,
                     ClosestCandidates& c) {
  if (claimed[id]) return;
  const Node n = g.nodeFromId(id);
  if (g.merged(n) || !g.active(n) || g.laplacian(n) != laplacian) return;
  const Descriptor& x = g.descriptor(n);
  float head = 0.0f;
  for (int j = 0; j < kHead; ++j) {
    const float d = q[j] - x[j];
    head += d * d;
  }
  if (ruledOut(head * kLowerBoundScale, bound, c)) return;
  const float d2 = distanceSquared(q, x);
  if (d2 >= bound) return;
  c.considerKeyed(d2, key, id);
}

}  // namespace microsnap::graph
