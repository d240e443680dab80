// microsnap bench net: the stream protocol on loopback, a sender and a
// receiver in one process, measured clean and under a flood, as JSON.
#pragma once

#include <string>
#include <vector>

namespace microsnap::app {

// microsnap bench net [--seconds S] [--flood-rate N] [--quality Q]: S seconds
// (default 10) of 30 frames/s of 640x480 JPEG (about 110 kB at quality 95)
// plus 200 Hz gyro, once clean and once while another thread sends N
// datagrams/s (default 100000) of garbage and of another session's fragments.
// --link SPEC (net::LinkSpec, e.g. "loss=2%,burst=5") runs the stream once
// more through an in-process lossy relay; --sweep through each of "none",
// "loss=1%", "loss=5%", "loss=2%,burst=5" and "loss=20%".  For each: frames
// delivered, their latency from capture to processing (and what the link
// added), datagrams lost and bytes sent.  Prints one JSON object on stdout.
int runNetBench(const std::vector<std::string>& args);

}  // namespace microsnap::app
