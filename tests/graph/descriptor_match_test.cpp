// The bounded scan of graph/descriptor_match.h, through the match index of
// graph/match_index.h, against the plain scan: the same closest candidates
// below the bound, in the same order, and the same verdicts, over random
// graphs with duplicates, places, merges, inactive nodes, claims and nodes
// added during the frame.
#include "graph/descriptor_match.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "graph/bearing_index.h"
#include "graph/match_index.h"
#include "graph/rotation.h"

namespace microsnap::graph {
namespace {

Descriptor randomUnitDescriptor(std::mt19937_64& rng) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  Descriptor d;
  float norm = 0.0f;
  for (float& v : d) {
    v = g(rng);
    norm += v * v;
  }
  for (float& v : d) v /= std::sqrt(norm);
  return d;
}

// `base` moved by noise of `sigma` per dimension, of unit length again (sigma 0: a copy).
Descriptor nearDescriptor(const Descriptor& base, float sigma, std::mt19937_64& rng) {
  if (sigma == 0.0f) return base;
  std::normal_distribution<float> g(0.0f, sigma);
  Descriptor d = base;
  float norm = 0.0f;
  for (float& v : d) {
    v += g(rng);
    norm += v * v;
  }
  for (float& v : d) v /= std::sqrt(norm);
  return d;
}

features::Bearing matchBearingDeg(double az, double el) {
  return {features::degToRad(az), features::degToRad(el)};
}

// A graph of prototypes seen as several nodes: copies (equal distances),
// near ones at the prototype's place (duplicates) and elsewhere (rivals in
// the ratio test), among random nodes; some merged, some inactive.
struct MatchWorld {
  ViewGraph graph;
  std::vector<Descriptor> prototypes;
  std::vector<features::Bearing> places;
};

void buildMatchWorld(MatchWorld& w, int nodes, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> az(-180.0, 180.0), el(-60.0, 60.0), jitter(-0.12, 0.12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::array<float, 6> sigmas{0.0f, 0.005f, 0.02f, 0.04f, 0.06f, 0.1f};
  for (int p = 0; p < 60; ++p) {
    w.prototypes.push_back(randomUnitDescriptor(rng));
    w.places.push_back(matchBearingDeg(az(rng), el(rng)));
  }
  for (int i = 0; i < nodes; ++i) {
    Descriptor d;
    features::Bearing b;
    if (u(rng) < 0.4) {
      d = randomUnitDescriptor(rng);
      b = matchBearingDeg(az(rng), el(rng));
    } else {
      const auto p = static_cast<std::size_t>(rng() % w.prototypes.size());
      d = nearDescriptor(w.prototypes[p], sigmas[rng() % sigmas.size()], rng);
      const features::Bearing& at = w.places[p];
      b = u(rng) < 0.6 ? features::Bearing{at.azimuth_rad + features::degToRad(jitter(rng)),
                                           at.elevation_rad + features::degToRad(jitter(rng))}
                       : matchBearingDeg(az(rng), el(rng));
    }
    const int laplacian = u(rng) < 0.02 ? 0 : (u(rng) < 0.5 ? 1 : -1);
    w.graph.addNode(d, laplacian, b, i, i);
  }
  // A point seen as many nodes of one sign: more copies at distance 0 than
  // the closest few hold.
  for (int i = 0; i < 20; ++i) {
    const features::Bearing& at = w.places[0];
    w.graph.addNode(w.prototypes[0], 1,
                    {at.azimuth_rad + features::degToRad(jitter(rng)),
                     at.elevation_rad + features::degToRad(jitter(rng))},
                    nodes + i, nodes + i);
  }
  const int n = w.graph.nodeCount();
  for (int k = 0; k < n; ++k) {
    w.graph.connect(w.graph.nodeFromId(static_cast<int>(rng() % n)),
                    w.graph.nodeFromId(static_cast<int>(rng() % n)), {1.0, 0.0});
  }
  for (int k = 0; k < n / 10; ++k) {  // inactive: every arc weakened to nothing
    w.graph.weaken(w.graph.nodeFromId(static_cast<int>(rng() % n)), 10.0f);
  }
  for (int k = 0; k < n / 40; ++k)
    w.graph.reactivate(w.graph.nodeFromId(static_cast<int>(rng() % n)));
  for (int k = 0; k < n / 10; ++k) {
    w.graph.merge(w.graph.nodeFromId(static_cast<int>(rng() % n)),
                  w.graph.nodeFromId(static_cast<int>(rng() % n)));
  }
}

struct MatchTally {
  int queries = 0, matched = 0, withSamePlace = 0, ambiguous = 0, closeUnderBound = 0;
};

// The world's nodes in a match index, each placed elsewhere first and some
// moved about (so that cells and their blocks fill and empty in another
// order than the ids), the merged ones taken out.
void indexMatchWorld(const MatchWorld& w, MatchIndex& index, std::mt19937_64& rng) {
  const ViewGraph& g = w.graph;
  const int n = g.nodeCount();
  std::uniform_real_distribution<double> az(-180.0, 180.0), el(-60.0, 60.0);
  for (int id = 0; id < n; ++id) index.place(id, matchBearingDeg(az(rng), el(rng)));
  for (int k = 0; k < 2 * n; ++k) {
    const int id = static_cast<int>(rng() % n);
    if (rng() % 3 == 0) {
      index.remove(id);
    } else {
      index.place(id, g.bearing(g.nodeFromId(id)));
    }
  }
  for (int id = 0; id < n; ++id) {
    if (g.merged(g.nodeFromId(id))) {
      index.remove(id);
    } else {
      index.place(id, g.bearing(g.nodeFromId(id)));
    }
  }
}

// One frame as the stage matches it: the local candidates (the index's
// query within the radius), then queries one after another with claims
// growing between them, each against the local candidates and then a wide
// slice by id; plainly, and through the index with the bound.  Nodes added
// after the frame began are in the index but not among the local candidates.
void compareOneFrame(MatchWorld& w, MatchIndex& index, const MatchRule& rule, std::mt19937_64& rng,
                     MatchTally& tally) {
  ViewGraph& g = w.graph;
  const int n = g.nodeCount();
  const features::Bearing& place = w.places[rng() % 2 == 0 ? 0 : rng() % w.places.size()];
  const features::Bearing axis{place.azimuth_rad + 0.3, place.elevation_rad - 0.1};
  const double radius_deg = 45.0;
  std::vector<int> local;
  index.query(axis, radius_deg, local);
  std::erase_if(local, [&](int id) {
    return bearingDistance_deg(g.bearing(g.nodeFromId(id)), axis) > radius_deg;
  });
  std::vector<int> cells;
  index.cellsNear(axis, radius_deg, cells);
  const MatchIndex::Local near{cells, axis, radius_deg, n};
  std::vector<char> claimed(static_cast<std::size_t>(n), 0);
  for (int k = 0; k < n / 20; ++k) claimed[rng() % n] = 1;
  for (int k = 0; k < 5; ++k) {  // new nodes of this frame, copies of local ones
    const Node copy = g.nodeFromId(local[rng() % local.size()]);
    const Descriptor d = g.descriptor(copy);  // copies: addNode() grows the maps
    const features::Bearing b = g.bearing(copy);
    const Node added = g.addNode(d, g.laplacian(copy), b, 0, 0);
    index.place(g.id(added), g.bearing(added));
    claimed.push_back(0);
  }
  std::vector<char> isLocal(static_cast<std::size_t>(g.nodeCount()), 0);
  for (const int id : local) isLocal[static_cast<std::size_t>(id)] = 1;
  const int wideStart = static_cast<int>(rng() % n);
  const float bound = rule.irrelevantFrom();
  ASSERT_TRUE(std::isfinite(bound));
  // The frame's features, matched one after another; the index is read for
  // all of them first.
  std::uniform_real_distribution<float> sigma(0.0f, 0.08f);
  std::vector<Descriptor> queries;
  std::vector<MatchIndex::Query> asked;
  for (int q = 0; q < 30; ++q) {
    queries.push_back(rng() % 4 == 0 ? g.descriptor(g.nodeFromId(local[rng() % local.size()]))
                                     : nearDescriptor(w.prototypes[rng() % w.prototypes.size()],
                                                      sigma(rng), rng));
  }
  queries[0] = w.prototypes[0];  // the copies' own descriptor
  for (const Descriptor& d : queries) asked.push_back({&d, rng() % 2 == 0 ? 1 : -1});
  asked[0].laplacian = 1;
  std::vector<std::vector<MatchIndex::Open>> open;
  index.openCandidates(near, asked, bound, open);
  for (std::size_t q = 0; q < queries.size(); ++q) {
    const Descriptor& query = queries[q];
    const int laplacian = asked[q].laplacian;
    ClosestCandidates plain, bounded;
    for (const int id : local) considerPlain(g, query, laplacian, id, claimed, plain);
    considerOpen(g, query, open[q], claimed, bound, bounded);
    for (int k = 0; k < n / 5; ++k) {
      const int id = (wideStart + k) % n;
      if (isLocal[static_cast<std::size_t>(id)] != 0) continue;
      considerPlain(g, query, laplacian, id, claimed, plain);
      considerBounded(g, query, laplacian, id, (std::int64_t{1} << 62) + k, claimed, bound,
                      bounded);
    }
    // The bounded list is the plain one's entries below the bound.
    std::vector<std::pair<float, int>> expected, got;
    for (const auto& e : plain.entries()) {
      if (e.d2 < bound) expected.emplace_back(e.d2, e.id);
    }
    for (const auto& e : bounded.entries()) got.emplace_back(e.d2, e.id);
    EXPECT_EQ(got, expected) << "query " << q;
    const MatchVerdict a = decide(g, plain, rule), b = decide(g, bounded, rule);
    EXPECT_EQ(a, b) << "query " << q;
    ++tally.queries;
    tally.matched += a.node >= 0 ? 1 : 0;
    tally.withSamePlace += a.samePlace.empty() ? 0 : 1;
    const auto top = plain.entries();
    tally.ambiguous += !top.empty() && top[0].d2 < rule.maxD2 && a.node < 0 ? 1 : 0;
    tally.closeUnderBound += expected.size() > 1 ? 1 : 0;
    // The best claims its node and its duplicates, as the stage's frame does.
    if (a.node >= 0) claimed[static_cast<std::size_t>(a.node)] = 1;
    for (const int other : a.samePlace) claimed[static_cast<std::size_t>(other)] = 1;
  }
}

TEST(DescriptorMatch, BoundedScanKeepsThePlainScansCandidatesAndVerdicts) {
  std::mt19937_64 rng(20261224);
  MatchTally tally;
  for (int world = 0; world < 6; ++world) {
    MatchWorld w;
    buildMatchWorld(w, 2000, rng);
    MatchIndex index(w.graph, 5.0);
    indexMatchWorld(w, index, rng);
    for (const double distance : {0.2, 0.3, 0.45}) {
      for (const double ratio : {0.6, 0.8, 1.0, 1.3}) {
        const MatchRule rule{static_cast<float>(distance * distance), ratio * ratio, 0.3};
        compareOneFrame(w, index, rule, rng, tally);
      }
    }
  }
  // Every branch of the verdict was taken, many times.
  EXPECT_GT(tally.matched, tally.queries / 10);
  EXPECT_GT(tally.withSamePlace, 50);
  EXPECT_GT(tally.ambiguous, 50);
  EXPECT_GT(tally.closeUnderBound, tally.queries / 10);
}

TEST(DescriptorMatch, IrrelevantFromHoldsInTheRatioTestsArithmetic) {
  for (const double distance : {0.0, 0.1, 0.3, 0.7}) {
    for (const double ratio : {0.1, 0.8, 0.95, 1.0, 2.0}) {
      const MatchRule rule{static_cast<float>(distance * distance), ratio * ratio, 0.3};
      const float b = rule.irrelevantFrom();
      EXPECT_GE(b, rule.maxD2);
      EXPECT_GE(rule.ratio2 * static_cast<double>(b), static_cast<double>(rule.maxD2));
      // And no looser than it needs to be: the float below fails one of the two.
      const float below = std::nextafter(b, 0.0f);
      if (b > 0.0f) {
        EXPECT_TRUE(below < rule.maxD2 ||
                    rule.ratio2 * static_cast<double>(below) < static_cast<double>(rule.maxD2));
      }
    }
  }
  EXPECT_TRUE(std::isinf(MatchRule{0.09f, 0.0, 0.3}.irrelevantFrom()));
}

// The cells left out near a view hold no node within its radius: every node
// placed within it is listed, whatever the view and radius.
TEST(BearingIndex, QueryListsEveryNodeWithinTheRadius) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> az(-180.0, 180.0), el(-90.0, 90.0), r(0.5, 120.0);
  std::vector<features::Bearing> at;
  BearingIndex index(5.0);
  for (int id = 0; id < 20000; ++id) {
    // Some on the cells' edges, some at the poles and the seam.
    const double a = rng() % 4 == 0 ? 5.0 * std::round(az(rng) / 5.0) : az(rng);
    const double e = rng() % 8 == 0 ? (rng() % 2 == 0 ? 90.0 : -90.0) : el(rng);
    at.push_back(matchBearingDeg(a, e));
    index.place(id, at.back());
  }
  for (int q = 0; q < 300; ++q) {
    const features::Bearing centre =
        rng() % 4 == 0 ? at[rng() % at.size()] : matchBearingDeg(az(rng), el(rng));
    const double radius = r(rng);
    std::vector<int> listed;
    index.query(centre, radius, listed);
    std::vector<char> isListed(at.size(), 0);
    for (const int id : listed) isListed[static_cast<std::size_t>(id)] = 1;
    for (std::size_t id = 0; id < at.size(); ++id) {
      if (bearingDistance_deg(at[id], centre) <= radius) {
        ASSERT_TRUE(isListed[id]) << "node " << id << " at radius " << radius;
      }
    }
  }
}

TEST(BearingIndex, BearingWithinDecidesAsTheDistanceDoes) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> az(-540.0, 540.0), el(-90.0, 90.0), r(0.0, 200.0);
  for (int k = 0; k < 200000; ++k) {
    const features::Bearing a = matchBearingDeg(az(rng), el(rng));
    features::Bearing b = matchBearingDeg(az(rng), el(rng));
    double radius = r(rng);
    if (k % 3 == 0) radius = bearingDistance_deg(a, b);  // on the edge
    if (k % 5 == 0) radius = std::nextafter(bearingDistance_deg(a, b), 0.0);
    ASSERT_EQ(bearingWithin_deg(a, b, radius), bearingDistance_deg(a, b) <= radius);
  }
}

}  // namespace
}  // namespace microsnap::graph
