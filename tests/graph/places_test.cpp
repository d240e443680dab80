// Places as sub-graphs (thesis 6.4's rooms) in the microsnapshot stage, on
// synthetic frames: matching stays within the current place, and the
// whole-graph check finds a place the camera came back to.
#include <gtest/gtest.h>

#include <random>

#include "graph/microsnapshot.h"
#include "synthetic_frames.h"

namespace microsnap::graph {
namespace {

const features::PinholeCamera kPlacesCamera =
    features::PinholeCamera::fromHorizontalFov(640, 480, 60);

using synthetic::Synthetic;

// A place mapped as the stage maps one: its features seen, half of them
// hidden for a while (so the others gain arcs to them, the context the
// closure guard checks), then all again.  Frames [from, from + 12).
void mapPlace(MicrosnapshotStage& stage, const std::vector<Synthetic>& f, FrameIndex from) {
  const std::vector<Synthetic> half(f.begin(), f.begin() + static_cast<long>(f.size() / 2));
  for (FrameIndex k = from; k < from + 4; ++k) stage.process(synthetic::frame(k, f));
  for (FrameIndex k = from + 4; k < from + 8; ++k) stage.process(synthetic::frame(k, half));
  for (FrameIndex k = from + 8; k < from + 12; ++k) stage.process(synthetic::frame(k, f));
}

MicrosnapshotParams placesOn(int checkEvery) {
  MicrosnapshotParams p;
  p.places = 1;
  p.placeCheckEvery = checkEvery;
  return p;
}

int nodesIn(const MicrosnapshotStage& stage, int place) {
  int n = 0;
  for (int id = 0; id < stage.graph().nodeCount(); ++id) {
    if (!stage.graph().merged(stage.graph().nodeFromId(id)) && stage.placeOf(id) == place) ++n;
  }
  return n;
}

TEST(Places, ANewPlaceMatchesOnlyItsOwnNodes) {
  const auto f = synthetic::makeFeatures(16, 31);
  for (const bool places : {true, false}) {
    MicrosnapshotParams p = placesOn(1'000'000);  // no whole-graph check
    p.places = places ? 1 : 0;
    MicrosnapshotStage stage(kPlacesCamera, p);
    mapPlace(stage, f, 0);
    ASSERT_EQ(stage.graph().nodeCount(), 16);
    EXPECT_EQ(stage.beginPlace(12), 1);
    EXPECT_EQ(stage.currentPlace(), 1);
    EXPECT_EQ(stage.placeCount(), 2);
    stage.process(synthetic::frame(12, {}));  // the view changed: no track carries over
    int refound = 0, added = 0;
    for (FrameIndex k = 13; k < 18; ++k) {
      const FrameReport r = stage.process(synthetic::frame(k, f));
      refound += r.refound;
      added += r.added;
    }
    if (places) {
      // The same features in the new place are its own nodes: the old
      // place's are not candidates.
      EXPECT_EQ(refound, 0);
      EXPECT_EQ(added, 16);
      EXPECT_EQ(nodesIn(stage, 0), 16);
      EXPECT_EQ(nodesIn(stage, 1), 16);
    } else {
      EXPECT_EQ(refound, 16);
      EXPECT_EQ(added, 0);
    }
  }
}

TEST(Places, NodesMadeSinceTheChangeMoveIntoTheNewPlace) {
  MicrosnapshotStage stage(kPlacesCamera, placesOn(1'000'000));
  mapPlace(stage, synthetic::makeFeatures(10, 32), 0);
  const auto g = synthetic::makeFeatures(10, 33);
  for (FrameIndex k = 12; k < 16; ++k)
    stage.process(synthetic::frame(k, g));  // made at 14, in place 0
  ASSERT_EQ(nodesIn(stage, 0), 20);
  stage.beginPlace(13);
  EXPECT_EQ(nodesIn(stage, 0), 10);
  EXPECT_EQ(nodesIn(stage, 1), 10);
  stage.enterPlace(0, 100);  // back; nothing made since frame 100
  EXPECT_EQ(stage.currentPlace(), 0);
  EXPECT_EQ(nodesIn(stage, 1), 10);
  EXPECT_EQ(stage.placeChanges(), 2);
  EXPECT_THROW(stage.enterPlace(7, 0), std::invalid_argument);
}

// A place begun when the camera was in fact still (or back) in a known one:
// the check finds the known place, takes the new one's nodes into it, and
// the mistaken place is gone.
TEST(Places, TheWholeGraphCheckFindsAPlaceBegunByMistake) {
  const auto f = synthetic::makeFeatures(16, 34);
  MicrosnapshotStage stage(kPlacesCamera, placesOn(30));
  mapPlace(stage, f, 0);
  stage.beginPlace(12);
  stage.process(synthetic::frame(12, {}));
  FrameIndex k = 13;
  for (; k < 30; ++k) stage.process(synthetic::frame(k, f));  // 16 new nodes in place 1
  ASSERT_EQ(nodesIn(stage, 1), 16);
  ASSERT_EQ(stage.currentPlace(), 1);
  stage.process(synthetic::frame(k++, f));  // the 31st frame processed: the check
  EXPECT_EQ(stage.currentPlace(), 0);
  EXPECT_EQ(stage.placeCount(), 1);
  EXPECT_EQ(stage.placeRepresentative(1), 0);
  EXPECT_EQ(nodesIn(stage, 0), 32);
  EXPECT_EQ(nodesIn(stage, 1), 0);
  EXPECT_EQ(stage.placeChanges(), 2);
}

// A real second place, and a return to the first the stage did not notice:
// the check finds the first place again, takes the nodes made since the view
// broke into it, and the second place keeps its own.
TEST(Places, AnUnnoticedReturnLeavesTheOtherPlaceItsNodes) {
  const auto f = synthetic::makeFeatures(16, 35), g = synthetic::makeFeatures(16, 36);
  MicrosnapshotStage stage(kPlacesCamera, placesOn(40));
  mapPlace(stage, f, 0);  // 12 frames processed
  stage.beginPlace(12);
  stage.process(synthetic::frame(12, {}));
  mapPlace(stage, g, 13);  // frames 13..24
  for (FrameIndex k = 25; k < 36; ++k) stage.process(synthetic::frame(k, g));
  const int own = nodesIn(stage, 1);  // g's, and a few duplicates the guard refused
  ASSERT_GE(own, 16);
  stage.process(synthetic::frame(36, {}));  // 37 processed
  // Back in f's place, unnoticed: f's features become place 1's nodes.
  FrameIndex k = 37;
  for (; k < 40; ++k) stage.process(synthetic::frame(k, f));
  ASSERT_EQ(nodesIn(stage, 1), own + 16);
  stage.process(synthetic::frame(k++, f));  // the 41st: the check
  EXPECT_EQ(stage.currentPlace(), 0);
  EXPECT_EQ(stage.placeCount(), 2);
  EXPECT_EQ(nodesIn(stage, 1), own);
  EXPECT_EQ(nodesIn(stage, 0), 32);
  // From now on the view is matched in place 0, where its nodes are.
  const FrameReport r = stage.process(synthetic::frame(k, f));
  EXPECT_EQ(r.added, 0);
}

// The check needs placeMergeMin of the view's features to re-find the other
// place: fewer look-alikes leave the current place as it is.
TEST(Places, AFewLookAlikesDoNotMoveThePlace) {
  const auto f = synthetic::makeFeatures(16, 37);
  MicrosnapshotParams p = placesOn(30);
  p.placeMergeMin = 17;  // more than the view has
  MicrosnapshotStage stage(kPlacesCamera, p);
  mapPlace(stage, f, 0);
  stage.beginPlace(12);
  stage.process(synthetic::frame(12, {}));
  for (FrameIndex k = 13; k < 31; ++k) stage.process(synthetic::frame(k, f));
  EXPECT_EQ(stage.currentPlace(), 1);
  EXPECT_EQ(stage.placeCount(), 2);
}

}  // namespace
}  // namespace microsnap::graph
