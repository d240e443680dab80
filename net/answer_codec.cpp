// The codecs of the receiver's answers (Nack, HelloAck, Report) and of the
// sender's parity: fixed layouts, specified in docs/PROTOCOL.md.
#include <algorithm>
#include <functional>
#include <stdexcept>

#include "net/payload_codec.h"

namespace microsnap::net {

void encodePayload(wire::Writer& w, const Nack& n) {
  if (n.missing.size() > kMaxNackIndices ||
      !std::is_sorted(n.missing.begin(), n.missing.end(), std::less_equal<>())) {
    throw std::invalid_argument("nack: at most " + std::to_string(kMaxNackIndices) +
                                " indices, strictly increasing");
  }
  w.put(n.frameId);
  w.put(static_cast<std::uint16_t>(n.missing.size()));
  w.put(std::uint16_t{0});
  for (const std::uint16_t i : n.missing) w.put(i);
}

void encodePayload(wire::Writer& w, const HelloAck& a) {
  w.put(a.nonce);
}

void encodePayload(wire::Writer& w, const Report& r) {
  w.put(r.expected);
  w.put(r.gaps);
  w.put(r.framesComplete);
  w.put(r.framesLost);
  w.put(r.fragmentsRebuilt);
  w.put(r.delay_us);
}

void encodePayload(wire::Writer& w, const Parity& p) {
  if (p.data.size() != shardBytes(p.totalBytes, p.blockSize, p.block) || p.blockSize == 0 ||
      p.blockSize > kMaxFecBlock || p.parityCount == 0 || p.parityCount > p.blockSize ||
      p.index >= p.parityCount) {
    throw std::invalid_argument("parity: a shard of the block's length, 1..blockSize shards");
  }
  w.put(p.frameId);
  w.put(p.count);
  w.put(p.totalBytes);
  w.put(p.frameCrc);
  w.put(p.capture_ns);
  w.put(p.block);
  w.put(p.blockSize);
  w.put(p.index);
  w.put(p.parityCount);
  w.put(std::uint8_t{0});
  w.putBytes(p.data);
}

std::optional<Nack> decodeNack(wire::Reader& r, std::string& why) {
  Nack n;
  n.frameId = r.get<std::uint32_t>();
  const auto count = r.get<std::uint16_t>();
  const auto reserved = r.get<std::uint16_t>();
  if (!r.ok() || reserved != 0 || count > kMaxNackIndices ||
      r.remaining() != std::size_t{count} * 2) {
    why = "nack: not 8 bytes and 2 per index (at most " + std::to_string(kMaxNackIndices) + ")";
    return {};
  }
  n.missing.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    n.missing[i] = r.get<std::uint16_t>();
    if (i > 0 && n.missing[i] <= n.missing[i - 1]) {
      why = "nack: fragment indices not strictly increasing";
      return {};
    }
  }
  return n;
}

std::optional<HelloAck> decodeHelloAck(wire::Reader& r, std::string& why) {
  HelloAck a;
  a.nonce = r.get<std::uint64_t>();
  if (!r.ok() || r.remaining() != 0 || a.nonce == 0) {
    why = "hello_ack: not 8 bytes of a nonzero nonce";
    return {};
  }
  return a;
}

std::optional<Report> decodeReport(wire::Reader& r, std::string& why) {
  Report out;
  out.expected = r.get<std::uint32_t>();
  out.gaps = r.get<std::uint32_t>();
  out.framesComplete = r.get<std::uint32_t>();
  out.framesLost = r.get<std::uint32_t>();
  out.fragmentsRebuilt = r.get<std::uint32_t>();
  out.delay_us = r.get<std::uint32_t>();
  if (!r.ok() || r.remaining() != 0) {
    why = "report: not " + std::to_string(kReportBytes) + " bytes";
    return {};
  }
  if (out.gaps > out.expected) {
    why = "report: " + std::to_string(out.gaps) + " sequence gaps of " +
          std::to_string(out.expected) + " datagrams expected";
    return {};
  }
  return out;
}

std::optional<Parity> decodeParity(wire::Reader& r, std::string& why) {
  Parity p;
  p.frameId = r.get<std::uint32_t>();
  p.count = r.get<std::uint16_t>();
  p.totalBytes = r.get<std::uint32_t>();
  p.frameCrc = r.get<std::uint32_t>();
  p.capture_ns = r.get<std::int64_t>();
  p.block = r.get<std::uint16_t>();
  p.blockSize = r.get<std::uint8_t>();
  p.index = r.get<std::uint8_t>();
  p.parityCount = r.get<std::uint8_t>();
  const auto reserved = r.get<std::uint8_t>();
  p.data = r.getBytes(r.remaining());
  if (!r.ok()) {
    why = "parity: shorter than its " + std::to_string(kParityHeaderBytes) + "-byte header";
    return {};
  }
  if (reserved != 0) {
    why = "parity: reserved byte set";
    return {};
  }
  // Parity is of fragments laid out as fragment() lays them: count follows from the size.
  const std::size_t fragments = (std::size_t{p.totalBytes} + kMaxFragmentData - 1) / kMaxFragmentData;
  if (p.totalBytes == 0 || p.totalBytes > kMaxFrameBytes || p.count != fragments) {
    why = "parity: " + std::to_string(p.count) + " fragments of a " +
          std::to_string(p.totalBytes) + "-byte frame do not add up";
    return {};
  }
  const std::size_t blocks =
      p.blockSize == 0 ? 0 : (std::size_t{p.count} + p.blockSize - 1) / p.blockSize;
  const std::size_t inBlock =
      p.block < blocks ? std::min<std::size_t>(p.blockSize, p.count - std::size_t{p.block} * p.blockSize)
                       : 0;
  if (p.blockSize == 0 || p.blockSize > kMaxFecBlock || p.block >= blocks ||
      p.parityCount == 0 || p.parityCount > inBlock || p.index >= p.parityCount) {
    why = "parity: shard " + std::to_string(p.index) + " of " + std::to_string(p.parityCount) +
          " of block " + std::to_string(p.block) + " (of " + std::to_string(p.blockSize) +
          " fragments) is not one of a " + std::to_string(p.count) +
          "-fragment frame's (blocks of 1.." + std::to_string(kMaxFecBlock) +
          ", at most one parity shard per fragment of the block)";
    return {};
  }
  if (p.data.size() != shardBytes(p.totalBytes, p.blockSize, p.block)) {
    why = "parity: " + std::to_string(p.data.size()) + " bytes of a block whose shards have " +
          std::to_string(shardBytes(p.totalBytes, p.blockSize, p.block));
    return {};
  }
  return p;
}

}  // namespace microsnap::net
