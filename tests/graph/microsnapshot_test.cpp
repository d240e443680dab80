// The microsnapshot stage on synthetic frames whose answer is known.
#include "graph/microsnapshot.h"

#include <gtest/gtest.h>

#include <map>
#include <random>

#include "synthetic_frames.h"

namespace microsnap::graph {
namespace {

const features::PinholeCamera kCamera = features::PinholeCamera::fromHorizontalFov(640, 480, 60);

using synthetic::frame;
using synthetic::makeFeatures;
using synthetic::Synthetic;

TEST(Microsnapshot, FeaturesBecomeNodesAfterThreeFrames) {
  MicrosnapshotStage stage(kCamera, {});
  const auto f = makeFeatures(10, 1);
  EXPECT_EQ(stage.process(frame(0, f)).added, 0);
  EXPECT_EQ(stage.process(frame(1, f)).added, 0);
  const FrameReport third = stage.process(frame(2, f));
  EXPECT_EQ(third.persistent, 10);
  EXPECT_EQ(third.added, 10);
  EXPECT_EQ(stage.graph().nodeCount(), 10);
}

TEST(Microsnapshot, AStillCameraDoesNotGrowTheGraph) {
  MicrosnapshotStage stage(kCamera, {});
  const auto f = makeFeatures(30, 2);
  for (int k = 0; k < 40; ++k) stage.process(frame(k, f));
  EXPECT_EQ(stage.graph().nodeCount(), 30);
  EXPECT_EQ(stage.graph().arcCount(), 0);  // nothing ever left the view
  const FrameReport last = stage.process(frame(40, f));
  EXPECT_EQ(last.continued, 30);
  EXPECT_EQ(last.added + last.refound, 0);
}

TEST(Microsnapshot, CapKeepsTheStrongestFifty) {
  MicrosnapshotStage stage(kCamera, {});
  const auto f = makeFeatures(80, 3);
  for (int k = 0; k < 3; ++k) stage.process(frame(k, f));
  const FrameReport r = stage.process(frame(3, f));
  EXPECT_EQ(r.persistent, 80);
  EXPECT_EQ(r.considered, 50);
  EXPECT_EQ(stage.graph().nodeCount(), 50);
  for (const Observation& o : r.observations) EXPECT_LT(o.keypoint, 50);  // by response
  // The report names every persistent keypoint, those the cap left out too.
  ASSERT_EQ(r.persistentKeypoints.size(), 80u);
  for (int i = 0; i < 80; ++i) EXPECT_EQ(r.persistentKeypoints[static_cast<std::size_t>(i)], i);
}

TEST(Microsnapshot, OnlyFeaturesSeenInARowAreNamedPersistent) {
  MicrosnapshotStage stage(kCamera, {});
  const auto steady = makeFeatures(20, 4);
  for (int k = 0; k < 3; ++k) stage.process(frame(k, steady));
  auto now = steady;
  const auto fresh = makeFeatures(5, 5);
  now.insert(now.end(), fresh.begin(), fresh.end());  // keypoints 20..24 appear now
  const FrameReport r = stage.process(frame(3, now));
  EXPECT_EQ(r.raw, 25);
  ASSERT_EQ(r.persistentKeypoints.size(), 20u);
  for (const int i : r.persistentKeypoints) EXPECT_LT(i, 20);
}

TEST(Microsnapshot, ArcsJoinVisibleFeaturesToThoseThatLeftAndCarryTheirRotation) {
  MicrosnapshotStage stage(kCamera, {});
  const auto f = makeFeatures(3, 4);
  for (int k = 0; k < 4; ++k) stage.process(frame(k, f));       // nodes 0, 1, 2
  const FrameReport r = stage.process(frame(4, {f[1], f[2]}));  // feature 0 left
  EXPECT_EQ(r.arcsAdded, 4);
  const ViewGraph& g = stage.graph();
  const Node n0 = g.nodeFromId(0), n1 = g.nodeFromId(1), n2 = g.nodeFromId(2);
  ASSERT_TRUE(g.findArc(n0, n1) && g.findArc(n1, n0) && g.findArc(n0, n2));
  EXPECT_FALSE(g.findArc(n1, n2));  // seen together: never joined
  const Rotation2 want = rotationBetween(kCamera.bearingAt(cv::Point2d(f[0].pt), {}),
                                         kCamera.bearingAt(cv::Point2d(f[1].pt), {}));
  EXPECT_NEAR(g.rotation(*g.findArc(n0, n1)).dyaw_deg, want.dyaw_deg, 1e-4);
  EXPECT_NEAR(g.rotation(*g.findArc(n0, n1)).dpitch_deg, want.dpitch_deg, 1e-4);
  EXPECT_NEAR(g.rotation(*g.findArc(n1, n0)).dyaw_deg, -want.dyaw_deg, 1e-4);
}

TEST(Microsnapshot, EachFeatureJoinsAtMostSevenOfTheDeparted) {
  MicrosnapshotStage stage(kCamera, {});
  const auto gone = makeFeatures(20, 5);
  const auto stay = makeFeatures(5, 6);
  std::vector<Synthetic> all = gone;
  all.insert(all.end(), stay.begin(), stay.end());
  for (int k = 0; k < 4; ++k) stage.process(frame(k, all));
  const FrameReport r = stage.process(frame(4, stay));
  EXPECT_EQ(r.arcsAdded, 5 * 7 * 2);
  for (int id = 20; id < 25; ++id) {
    int degree = 0;
    for (Digraph::OutArcIt a(stage.graph().digraph(), stage.graph().nodeFromId(id));
         a != lemon::INVALID; ++a) {
      ++degree;
    }
    EXPECT_EQ(degree, 7);
  }
}

TEST(Microsnapshot, SameSeedSameGraphOtherSeedOtherChoice) {
  const auto gone = makeFeatures(30, 7);
  const auto stay = makeFeatures(10, 8);
  std::vector<Synthetic> all = gone;
  all.insert(all.end(), stay.begin(), stay.end());
  auto run = [&](std::uint64_t seed) {
    MicrosnapshotParams p;
    p.seed = seed;
    MicrosnapshotStage stage(kCamera, p);
    for (int k = 0; k < 4; ++k) stage.process(frame(k, all));
    stage.process(frame(4, stay));
    std::map<std::pair<int, int>, double> arcs;
    const ViewGraph& g = stage.graph();
    for (Digraph::ArcIt a(g.digraph()); a != lemon::INVALID; ++a) {
      arcs[{g.id(g.digraph().source(a)), g.id(g.digraph().target(a))}] = g.rotation(a).dyaw_deg;
    }
    return arcs;
  };
  EXPECT_EQ(run(11), run(11));
  EXPECT_NE(run(11), run(12));
}

TEST(Microsnapshot, AFeatureSeenAgainAfterAGapIsReFoundNotAdded) {
  MicrosnapshotStage stage(kCamera, {});
  const auto f = makeFeatures(12, 9);
  for (int k = 0; k < 4; ++k) stage.process(frame(k, f));
  const std::vector<Synthetic> few(f.begin(), f.begin() + 6);
  for (int k = 4; k < 8; ++k) stage.process(frame(k, few));  // six of them hide for 4 frames
  int refound = 0;
  for (int k = 8; k < 12; ++k) refound += stage.process(frame(k, f)).refound;
  EXPECT_EQ(stage.graph().nodeCount(), 12);
  EXPECT_EQ(refound, 6);
}

// Duplicates: one physical point with two nodes.  A twin is a second
// detection of a feature a pixel away whose descriptor differs a little (SURF
// finds some blobs at two scales; a track that broke comes back slightly
// changed).
std::vector<float> nudged(const std::vector<float>& d, std::uint64_t seed, float by) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0, 1);
  std::vector<float> e(d.size());
  float n = 0;
  for (float& v : e) {
    v = g(rng);
    n += v * v;
  }
  std::vector<float> out(d.size());
  float m = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    out[i] = d[i] + by * e[i] / std::sqrt(n);
    m += out[i] * out[i];
  }
  for (float& v : out) v /= std::sqrt(m);
  return out;
}

std::vector<float> midway(const std::vector<float>& a, const std::vector<float>& b) {
  std::vector<float> out(a.size());
  float m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    out[i] = a[i] + b[i];
    m += out[i] * out[i];
  }
  for (float& v : out) v /= std::sqrt(m);
  return out;
}

TEST(Duplicates, APointDetectedTwiceInAFrameGetsOneNode) {
  auto run = [](double samePlace_deg, int& skipped) {
    MicrosnapshotParams p;
    p.samePlace_deg = samePlace_deg;
    MicrosnapshotStage stage(kCamera, p);
    auto f = makeFeatures(10, 31);
    f.push_back({f[0].pt + cv::Point2f(0.8f, 0.3f), nudged(f[0].descriptor, 1, 0.05f)});
    skipped = 0;
    for (int k = 0; k < 5; ++k) skipped += stage.process(frame(k, f)).duplicatesSkipped;
    return stage.graph().nodeCount();
  };
  int skipped = 0;
  EXPECT_EQ(run(0.3, skipped), 10);
  EXPECT_EQ(skipped, 3);             // frames 2, 3 and 4: the twin is left out each time
  EXPECT_EQ(run(0.0, skipped), 11);  // "one place" no wider than a point: the old duplicate
  EXPECT_EQ(skipped, 0);
}

// Frames 0-3 see ten features and a twin of the first as a node of its own
// (samePlace_deg 0 lets it be made); frame 4 sees neither the first nor its
// twin; from frame 5 the first comes back alone, its descriptor midway
// between the two nodes', so each is as good a match as the other.
struct TwinReturn {
  MicrosnapshotStage stage;
  std::vector<FrameReport> reports;
  // `apart_px`: the twin's distance to the right of the first, or to its left
  // when that leaves the image.
  explicit TwinReturn(double samePlaceAfter_deg, float apart_px = 0.85f)
      : stage(kCamera, [] {
          MicrosnapshotParams p;
          p.samePlace_deg = 0;
          return p;
        }()) {
    auto f = makeFeatures(10, 32);
    const float dx = f[0].pt.x + apart_px < 600.0f ? apart_px : -apart_px;
    const Synthetic twin{f[0].pt + cv::Point2f(dx, 0.3f), nudged(f[0].descriptor, 2, 0.05f)};
    std::vector<Synthetic> withTwin = f;
    withTwin.push_back(twin);
    for (int k = 0; k < 4; ++k) stage.process(frame(k, withTwin));
    const std::vector<Synthetic> without(f.begin() + 1, f.end());
    stage.process(frame(4, without));
    MicrosnapshotParams p = stage.params();
    p.samePlace_deg = samePlaceAfter_deg;
    stage.setParams(p);
    std::vector<Synthetic> back = f;
    back[0].descriptor = midway(f[0].descriptor, twin.descriptor);
    for (int k = 5; k < 9; ++k) reports.push_back(stage.process(frame(k, back)));
  }
};

TEST(Duplicates, AReFoundPointMergesItsDuplicateInsteadOfMakingAThird) {
  TwinReturn t(0.3);
  const ViewGraph& g = t.stage.graph();
  ASSERT_EQ(g.nodeCount(), 11);  // no node was added
  EXPECT_EQ(g.liveNodeCount(), 10);
  const FrameReport& back = t.reports[2];  // frame 7: the first is persistent again
  EXPECT_EQ(back.refound, 1);
  EXPECT_EQ(back.added, 0);
  ASSERT_EQ(back.merges.size(), 1u);
  const auto [gone, keep] = back.merges[0];
  EXPECT_TRUE((gone == 10 && keep == 0) || (gone == 0 && keep == 10)) << gone << " " << keep;
  EXPECT_EQ(g.representative(gone), keep);
  // Each was made in frame 2 and seen in 3; then frames 7 and 8.
  EXPECT_EQ(g.observations(g.nodeFromId(keep)), 2 + 2 + 2);
  // The merged id is matched no more: later frames re-find the keeper alone.
  EXPECT_TRUE(t.reports[3].merges.empty());
  for (const Observation& o : t.reports[3].observations) EXPECT_NE(o.node, gone);
}

TEST(Duplicates, WithoutSamePlaceTheTwinsAreAmbiguousAndAThirdNodeIsMade) {
  TwinReturn t(0.0);
  EXPECT_EQ(t.stage.graph().nodeCount(), 12);
  EXPECT_EQ(t.stage.graph().liveNodeCount(), 12);
  EXPECT_EQ(t.reports[2].added, 1);
  EXPECT_TRUE(t.reports[2].merges.empty());
}

TEST(Duplicates, ALookAlikeElsewhereIsStillARival) {
  // The twin 150 px away (about 14 degrees): two places alike, as aliasing
  // makes them; the ratio test must still refuse to choose.
  TwinReturn t(0.3, 150.0f);
  EXPECT_EQ(t.stage.graph().nodeCount(), 12);
  EXPECT_EQ(t.reports[2].added, 1);
  EXPECT_TRUE(t.reports[2].merges.empty());
}

// A closure that would move the estimate 20 degrees, where the drift since
// allows 1.5: the scene is seen again after a second away, and the estimate
// has drifted 20 degrees in yaw meanwhile (the slack is opened to 30 so the
// match is plausible).  Twenty features along the horizon come back together.
class FarClosure : public ::testing::Test {
 protected:
  static std::vector<Synthetic> band() {
    std::vector<Synthetic> f = makeFeatures(20, 21);
    for (std::size_t i = 0; i < f.size(); ++i) {
      f[i].pt = {40.0f + 28.0f * static_cast<float>(i), 236.0f + static_cast<float>(i % 3) * 4.0f};
    }
    return f;
  }
  // Frames 0-4 see the band at yaw 0, 5-7 half of it (the arcs from the half
  // that stays to the half that left are the context the guard checks), 8-28
  // nothing, from 29 on the whole band again with the estimate at yaw 20.
  // The report of each returning frame.
  static void leave(MicrosnapshotStage& stage, const std::vector<Synthetic>& f) {
    const std::vector<Synthetic> half(f.begin(), f.begin() + 10);
    for (FrameIndex k = 0; k < 5; ++k) stage.process(frame(k, f));
    for (FrameIndex k = 5; k < 8; ++k) stage.process(frame(k, half));
    for (FrameIndex k = 8; k < 29; ++k) stage.process(frame(k, {}));
  }
  // What frames 29-35 accepted and refused as unconfirmed when `seen` was
  // left as leave() leaves it and `back` returns with the estimate drifted 20
  // degrees, and the nodes after.
  struct Returned {
    int accepted = 0, unconfirmed = 0, nodes = 0;
  };
  static Returned returnDrifted(const std::vector<Synthetic>& seen,
                                const std::vector<Synthetic>& back) {
    MicrosnapshotParams p;
    p.closureSlack_deg = 30.0;
    MicrosnapshotStage stage(kCamera, p);
    leave(stage, seen);
    Returned out;
    for (FrameIndex k = 29; k < 36; ++k) {
      const FrameReport r =
          stage.process(frame(k, back, features::Orientation::fromDegrees(20, 0)));
      out.accepted += r.closuresAccepted;
      out.unconfirmed += r.closuresUnconfirmed;
    }
    out.nodes = stage.graph().nodeCount();
    return out;
  }
  static std::vector<FrameReport> run(MicrosnapshotParams p, int returning, int* nodes = nullptr) {
    p.closureSlack_deg = 30.0;
    MicrosnapshotStage stage(kCamera, p);
    const std::vector<Synthetic> f = band();
    leave(stage, f);
    std::vector<FrameReport> out;
    for (FrameIndex k = 29; k < 29 + returning; ++k) {
      out.push_back(stage.process(frame(k, f, features::Orientation::fromDegrees(20, 0))));
    }
    if (nodes) *nodes = stage.graph().nodeCount();
    return out;
  }
};

TEST_F(FarClosure, JointlySupportedInThreeFramesInARowItIsAccepted) {
  int nodes = 0;
  const std::vector<FrameReport> r = run({}, 6, &nodes);
  // Frames 29, 30: not yet persistent.  31, 32: pending (one and two frames
  // of the same correction).  33: the third, all twenty re-found.
  EXPECT_EQ(r[2].closuresPending, 20);
  EXPECT_EQ(r[2].refound + r[2].added, 0);
  EXPECT_EQ(r[3].closuresPending, 20);
  EXPECT_EQ(r[4].closuresAccepted, 20);
  EXPECT_EQ(r[4].closuresUnconfirmed, 0);
  EXPECT_EQ(r[5].continued, 20);
  EXPECT_EQ(nodes, 20);  // no duplicate of the band
}

TEST_F(FarClosure, TooFewSupportersAreRefusedAndBecomeNewNodes) {
  MicrosnapshotParams p;
  p.guardJointMin = 21;  // one more than can agree
  int nodes = 0;
  const std::vector<FrameReport> r = run(p, 6, &nodes);
  EXPECT_EQ(r[2].closuresUnconfirmed, 20);
  EXPECT_EQ(r[2].closuresRejected, 20);
  EXPECT_EQ(r[2].added, 20);
  int accepted = 0;
  for (const FrameReport& f : r) accepted += f.closuresAccepted;
  EXPECT_EQ(accepted, 0);
  EXPECT_EQ(nodes, 40);
}

TEST_F(FarClosure, OneFrameOfAgreementIsEnoughOnlyWhenSoSet) {
  MicrosnapshotParams p;
  p.guardConfirmFrames = 1;
  const std::vector<FrameReport> r = run(p, 3);
  EXPECT_EQ(r[2].closuresPending, 0);
  EXPECT_EQ(r[2].closuresAccepted, 20);
}

TEST_F(FarClosure, AFrameWithoutThePlaceStartsTheCountAgain) {
  MicrosnapshotParams p;
  p.closureSlack_deg = 30.0;
  MicrosnapshotStage stage(kCamera, p);
  const std::vector<Synthetic> f = band();
  leave(stage, f);
  const auto drifted = features::Orientation::fromDegrees(20, 0);
  int pending = 0, accepted = 0;
  for (FrameIndex k = 29; k < 33; ++k) {  // persistent from 31: pending in 31, 32
    const FrameReport r = stage.process(frame(k, f, drifted));
    pending += r.closuresPending;
    accepted += r.closuresAccepted;
  }
  stage.process(frame(33, {}, drifted));  // one frame without it
  std::vector<FrameReport> r;
  for (FrameIndex k = 34; k < 40; ++k) r.push_back(stage.process(frame(k, f, drifted)));
  EXPECT_EQ(pending, 40);
  EXPECT_EQ(accepted, 0);
  // Persistent again from 36; pending 36, 37; accepted in 38.
  EXPECT_EQ(r[2].closuresPending, 20);
  EXPECT_EQ(r[3].closuresPending, 20);
  EXPECT_EQ(r[4].closuresAccepted, 20);
  EXPECT_EQ(stage.graph().nodeCount(), 20);
}

// Spread over the image (elevations to +-20 degrees), one feature's smallest
// rotation onto its node is not the 20-degree yaw the estimate drifted: the
// context of each is checked with the correction fitted to them all.
TEST_F(FarClosure, SpreadOverTheImageTheyAreCheckedWithTheJointCorrection) {
  const std::vector<Synthetic> f = makeFeatures(20, 21);
  const Returned r = returnDrifted(f, f);
  EXPECT_EQ(r.accepted, 20);
  EXPECT_EQ(r.nodes, 20);
}

// Half the band comes back: the ten agree on one correction, but their graph
// neighbours (the half that left before them) are not where it puts them.
TEST_F(FarClosure, SupportersWhoseNeighboursAreMissingAreRefused) {
  const std::vector<Synthetic> f = band();
  const Returned r = returnDrifted(f, {f.begin(), f.begin() + 10});
  EXPECT_EQ(r.accepted, 0);
  EXPECT_EQ(r.unconfirmed, 10);
  EXPECT_EQ(r.nodes, 30);
}

TEST_F(FarClosure, AClosureWithinTheDriftNeedsNoJointTest) {
  // The same return with no drift: the closures move nothing and are
  // accepted in the first frame they are tested, as the context guard says.
  MicrosnapshotParams p;
  p.closureSlack_deg = 30.0;
  MicrosnapshotStage stage(kCamera, p);
  const std::vector<Synthetic> f = band();
  leave(stage, f);
  FrameReport last;
  for (FrameIndex k = 29; k < 32; ++k) last = stage.process(frame(k, f));
  EXPECT_EQ(last.closuresAccepted, 20);
  EXPECT_EQ(last.closuresPending, 0);
}

TEST(Microsnapshot, BadFramesAreNamed) {
  MicrosnapshotStage stage(kCamera, {});
  FrameInput in = frame(0, makeFeatures(3, 10));
  in.descriptors = cv::Mat(2, 64, CV_32F);
  EXPECT_THROW(stage.process(in), std::invalid_argument);
  MicrosnapshotParams p;
  EXPECT_THROW(p.set("guardThreshold", "1.5"), std::invalid_argument);
  EXPECT_THROW(p.set("noSuchParameter", "1"), std::invalid_argument);
  p.set("connections", "5");
  EXPECT_EQ(p.connections, 5);
}

}  // namespace
}  // namespace microsnap::graph

namespace microsnap::graph {
namespace {

// A featureless stretch (a ceiling passed at speed: no feature for a few
// frames) once split the graph into islands, and the target stayed
// unreachable for seconds although the gyro knew the orientation throughout.
class FeaturelessGap : public ::testing::Test {
 protected:
  // Frames 0-4 see set A at yaw 0; 5-9 see nothing while the camera turns on;
  // from 10 on set B at yaw 60 (nodes from frame 12, after three frames).
  static features::Orientation at(FrameIndex k) {
    return {features::degToRad(std::min<double>(60.0, std::max<FrameIndex>(0, k - 4) * 10.0)), 0.0,
            0.0};
  }
  FrameReport step(MicrosnapshotStage& stage, FrameIndex k) {
    const std::vector<Synthetic> none;
    return stage.process(frame(k, k < 5 ? a_ : k < 10 ? none : b_, at(k)));
  }
  Route routeTo(const MicrosnapshotStage& stage, int target) {
    return planner_.find(stage.graph(), stage.routeSources(), stage.graph().nodeFromId(target),
                         RouteAlgorithm::Dijkstra);
  }
  // The true rotation from frame k's optical axis to node `id`'s bearing.
  static Rotation2 truth(const MicrosnapshotStage& stage, FrameIndex k, int id) {
    const features::Bearing axis =
        features::bearingOf(features::cameraToWorld(at(k)) * cv::Vec3d(0, 0, 1));
    return rotationBetween(axis, stage.graph().bearing(stage.graph().nodeFromId(id)));
  }
  std::vector<Synthetic> a_ = makeFeatures(12, 41), b_ = makeFeatures(12, 42);
  RoutePlanner planner_;
};

TEST_F(FeaturelessGap, TheGyroCarriesTheRouteAcrossAndJoinsTheNodes) {
  MicrosnapshotStage stage(kCamera, {});
  for (FrameIndex k = 0; k < 5; ++k) step(stage, k);
  const int target = 0;  // a node of set A
  ASSERT_EQ(stage.graph().nodeCount(), 12);
  for (FrameIndex k = 5; k < 10; ++k) {
    step(stage, k);
    EXPECT_TRUE(stage.sourcesAcrossGap());
    EXPECT_EQ(stage.framesWithoutNodes(), k - 4);
    const Route r = routeTo(stage, target);
    ASSERT_TRUE(r.reachable) << "frame " << k;
    const Rotation2 want = truth(stage, k, target);
    EXPECT_NEAR(r.net.dyaw_deg, want.dyaw_deg, 1e-6) << "frame " << k;
    EXPECT_NEAR(r.net.dpitch_deg, want.dpitch_deg, 1e-6) << "frame " << k;
  }
  int across = 0;
  for (FrameIndex k = 10; k < 14; ++k) across += step(stage, k).arcsAcrossGap;
  EXPECT_EQ(stage.graph().nodeCount(), 24);
  EXPECT_EQ(across, 2 * 12 * 7);  // every new node to `connections` (7) of A, both ways
  EXPECT_FALSE(stage.sourcesAcrossGap());
  const Route r = routeTo(stage, target);
  ASSERT_TRUE(r.reachable);
  EXPECT_EQ(r.why, Route::Unreachable::No);
  EXPECT_GE(r.path.size(), 2u);  // through an arc across the gap
  const Rotation2 want = truth(stage, 13, target);
  EXPECT_NEAR(r.net.dyaw_deg, want.dyaw_deg, 1e-6);
  EXPECT_LT(want.dyaw_deg, -30.0);  // a turn back to the left
}

TEST_F(FeaturelessGap, WithoutTheBridgeTheTargetIsUnreachableAndItIsSaidWhy) {
  MicrosnapshotParams p;
  p.gapBridge_s = 0;
  MicrosnapshotStage stage(kCamera, p);
  for (FrameIndex k = 0; k < 5; ++k) step(stage, k);
  step(stage, 5);
  Route r = routeTo(stage, 0);
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.why, Route::Unreachable::NothingInView);
  for (FrameIndex k = 6; k < 14; ++k) step(stage, k);
  r = routeTo(stage, 0);
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.why, Route::Unreachable::NotJoined);
  EXPECT_EQ(r.settled, 12);  // the view's island: set B
  EXPECT_EQ(
      planner_.find(stage.graph(), stage.routeSources(), lemon::INVALID, RouteAlgorithm::AStar).why,
      Route::Unreachable::NoTarget);
}

}  // namespace
}  // namespace microsnap::graph
