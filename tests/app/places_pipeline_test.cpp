// Places in the pipeline, on the bundled two-room world: the new room is
// noticed and mapped in its own sub-graph, the way back is found by the
// keyframes (two-rooms.msnap) or by the whole-graph check
// (two-rooms-unnoticed.msnap), and routes from the room to the summit go
// through the door; without places the room is never mapped.
#include <gtest/gtest.h>

#include "app/simulation/experiment.h"

namespace microsnap::app {
namespace {

const std::string kRoomsDir = std::string(MICROSNAP_TEST_ASSETS) + "/scripts/";

struct PlacesRun {
  ExperimentSummary summary;
  int frames = 0;
  int placeDisagrees = 0;  // frames whose place is not the script's (by the first frames' map)
  int routedInRoom = 0, throughTheDoor = 0, routedOutside = 0, doorsOutside = 0;
};

PlacesRun runRooms(const std::string& name, bool places) {
  HeadlessScript s = loadScript(kRoomsDir + name);
  s.params.push_back({"places", places ? "1" : "0", 0});
  PlacesRun r;
  r.summary = runExperiment(s, [&](const FrameRecord& f) {
    ++r.frames;
    const int truth = s.placeAt(f.t_s);
    // The stage numbers places as it meets them: the summit 0, the room 1.
    if (f.pipeline.place != truth) ++r.placeDisagrees;
    // A route from the last nodes seen across a featureless gap (the first
    // frames through the door) starts where those were.
    if (!f.pipeline.route.reachable || f.pipeline.routeAcrossGap) return;
    if (truth == 1) {
      ++r.routedInRoom;
      if (f.pipeline.routeDoors == 1) ++r.throughTheDoor;
    } else {
      ++r.routedOutside;
      if (f.pipeline.routeDoors != 0) ++r.doorsOutside;
    }
  });
  return r;
}

TEST(PlacesPipeline, TwoRoomsEachTheirOwnSubGraphAndTheRouteThroughTheDoor) {
  const PlacesRun r = runRooms("two-rooms.msnap", true);
  const ExperimentSummary& s = r.summary;
  EXPECT_TRUE(s.passed());
  EXPECT_EQ(s.placesVisited, 2);
  EXPECT_EQ(s.doorPassages, 2);
  EXPECT_EQ(s.places, 2);
  EXPECT_EQ(s.placeChanges, 2);     // in, and out again
  EXPECT_EQ(s.relocalizations, 1);  // the summit recognized on the way back
  EXPECT_EQ(s.crossPlaceMatches, 0);
  EXPECT_EQ(s.nodesInWrongPlace, 0);
  EXPECT_GT(s.doorArcs, 0);
  // Each change is noticed within the relocalization's few frames.
  EXPECT_LE(r.placeDisagrees, 2 * 4);
  // In the room the target (on the summit) is reached through the door, and
  // back outside without one.
  EXPECT_GT(r.routedInRoom, 300);
  EXPECT_EQ(r.throughTheDoor, r.routedInRoom);
  EXPECT_GT(r.routedOutside, 300);
  EXPECT_EQ(r.doorsOutside, 0);
}

TEST(PlacesPipeline, WithoutPlacesTheRoomIsNeverMapped) {
  const PlacesRun r = runRooms("two-rooms.msnap", false);
  // Lost in the room: nothing known looks like it, so it stays unmapped
  // until the summit is seen again.
  EXPECT_GT(r.summary.framesNotMapped, 400);
  EXPECT_EQ(r.summary.places, 1);
  EXPECT_EQ(r.summary.doorArcs, 0);
}

TEST(PlacesPipeline, AnUnnoticedReturnIsFoundByTheWholeGraphCheck) {
  const PlacesRun r = runRooms("two-rooms-unnoticed.msnap", true);
  const ExperimentSummary& s = r.summary;
  EXPECT_TRUE(s.passed());
  EXPECT_EQ(s.places, 2);
  EXPECT_EQ(s.placeChanges, 2);
  EXPECT_EQ(s.relocalizations, 0);  // the keyframes never answered: the check did
  EXPECT_EQ(s.crossPlaceMatches, 0);
  EXPECT_EQ(s.nodesInWrongPlace, 0);
}

}  // namespace
}  // namespace microsnap::app
