// --map MAP and --save MAP for the stream commands (`live`, `replay`): start
// on a saved map (its graph and keyframes; the first frames are relocalized
// against it), and keep the map the stream leaves when it ends.
#pragma once

#include <string>

#include "app/cli/cli.h"
#include "app/stream/stream_processor.h"

namespace microsnap::app {

inline const char* const kMapOptionsHelp =
    R"(  --map MAP             start on this saved map: where the camera looks in it is
                        found from its keyframes before anything is mapped
  --save MAP            keep the map (graph and keyframes) in MAP when the stream ends
)";

// --map's file, checked to be a map of this version (a UsageError naming it
// otherwise); empty without --map.
std::string checkedMapFrom(const Options& o);
// Checks --map's file (above) and makes `p` start on it.  No --map: nothing.
void startOnMapFrom(const Options& o, StreamProcessor& p);
// With --save, writes the map `p` leaves (made by `source`); prints what was
// saved, or why it could not be, on stderr.  False when it could not be.
bool saveMapFrom(const Options& o, const StreamProcessor& p, const std::string& source);

}  // namespace microsnap::app
