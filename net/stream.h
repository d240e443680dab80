// What the receiver hands to processing, in arrival order: the sender's hello,
// complete frames, gyro readings, and the end of the stream.  A replay reader
// produces the same items, so live and replay share one processing path.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "net/protocol.h"

namespace microsnap::net {

struct HelloItem {
  Hello hello;
  std::string sender;         // "address:port"
  std::uint32_t session = 0;  // the sender's session id (0: not from a network)
  // The first hello of a session the receiver followed after another one (a
  // sender that restarted, or took over a session gone silent).  Its items
  // continue on the stream's clock (the receiver moves them there), so a map
  // can continue across; whether it may depends on the camera (sameCamera).
  bool replacesSession = false;
};

struct FrameItem {
  std::uint32_t frameId = 0;
  std::int64_t capture_ns = 0;      // sender's clock
  std::vector<std::uint8_t> bytes;  // the image file (JPEG), CRC-checked
  std::string source;               // where the bytes came from, for messages (replay: the file)
};

struct GyroItem {
  std::vector<GyroReading> readings;  // in time order
  std::uint32_t lostBefore = 0;       // readings the network lost just before these
};

struct EndItem {
  std::string reason;  // "bye", "stopped", "end of recording"
};

using StreamItem = std::variant<HelloItem, FrameItem, GyroItem, EndItem>;

}  // namespace microsnap::net
