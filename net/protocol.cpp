#include "net/protocol.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>

#include "net/limits.h"
#include "net/payload_codec.h"
#include "net/wire.h"

namespace microsnap::net {

using wire::Reader;
using wire::Writer;

namespace {

constexpr std::size_t kCrcOffset = 28;

// The datagram CRC covers header and payload with the CRC field read as zero.
std::uint32_t datagramCrc(std::span<const std::uint8_t> signedPart) {
  static constexpr std::array<std::uint8_t, 4> kZero{};
  std::uint32_t c = crc32(signedPart.first(kCrcOffset));
  c = crc32(kZero, c);
  return crc32(signedPart.subspan(kHeaderBytes), c);
}

std::array<std::uint8_t, kTagBytes> tagOf(std::span<const std::uint8_t> bytes, const Key& key) {
  std::array<std::uint8_t, kTagBytes> tag{};
  unsigned int length = 0;
  HMAC(EVP_sha256(), key.bytes.data(), static_cast<int>(key.bytes.size()), bytes.data(),
       bytes.size(), tag.data(), &length);
  return tag;
}

bool finite(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

void encodePayload(Writer& w, const Hello& h) {
  if (h.name.size() > kMaxNameBytes)
    throw std::invalid_argument("hello: name longer than 64 bytes");
  if (h.k3 != 0) {
    throw std::invalid_argument(
        "hello: the camera's k3 radial term cannot be sent (protocol 3 carries k1 k2 p1 p2)");
  }
  w.put(h.width);
  w.put(h.height);
  for (double v : {h.fx, h.fy, h.cx, h.cy}) w.putDouble(v);
  w.put(static_cast<std::uint8_t>(h.radtan ? 1 : 0));
  for (double v : h.distortion) w.putDouble(v);
  w.putDouble(h.frameRate_hz);
  w.putDouble(h.gyroRate_hz);
  w.put(h.origin_ns);
  for (double v : h.start) w.putDouble(v);
  w.put(h.wall_ns);
  w.put(h.sessionStartWall_ns);
  w.put(std::uint64_t{0});  // receiver nonce: reserved for the answer channel
  w.put(static_cast<std::uint8_t>(h.name.size()));
  w.putBytes({reinterpret_cast<const std::uint8_t*>(h.name.data()), h.name.size()});
}

void encodePayload(Writer& w, const Fragment& f) {
  if (f.data.size() > kMaxFragmentData) throw std::invalid_argument("fragment: too much data");
  w.put(f.frameId);
  w.put(f.index);
  w.put(f.count);
  w.put(f.totalBytes);
  w.put(f.frameCrc);
  w.put(f.offset);
  w.put(f.capture_ns);
  w.putBytes(f.data);
}

void encodePayload(Writer& w, const GyroBatch& g) {
  if (g.readings.empty() || g.readings.size() > kMaxGyroPerBatch) {
    throw std::invalid_argument("gyro batch: 1.." + std::to_string(kMaxGyroPerBatch) + " readings");
  }
  w.put(g.firstIndex);
  w.put(static_cast<std::uint16_t>(g.readings.size()));
  w.put(std::uint16_t{0});
  for (const GyroReading& r : g.readings) {
    w.put(r.t_ns);
    for (double v : r.rate_rad_s) w.putDouble(v);
  }
}

void encodePayload(Writer& w, const Bye& b) {
  w.put(b.framesSent);
  w.put(b.gyroSent);
}

// The payload parsers: a value, or nothing and `why` says what was wrong.
std::optional<Hello> decodeHello(Reader& r, std::string& why) {
  Hello h;
  h.width = r.get<std::uint16_t>();
  h.height = r.get<std::uint16_t>();
  h.fx = r.getDouble();
  h.fy = r.getDouble();
  h.cx = r.getDouble();
  h.cy = r.getDouble();
  const auto radtan = r.get<std::uint8_t>();
  for (double& v : h.distortion) v = r.getDouble();
  h.frameRate_hz = r.getDouble();
  h.gyroRate_hz = r.getDouble();
  h.origin_ns = r.get<std::int64_t>();
  for (double& v : h.start) v = r.getDouble();
  h.wall_ns = r.get<std::int64_t>();
  h.sessionStartWall_ns = r.get<std::int64_t>();
  const auto receiverNonce = r.get<std::uint64_t>();
  const auto nameBytes = r.get<std::uint8_t>();
  const auto name = r.getBytes(nameBytes);
  if (!r.ok() || r.remaining() != 0 || nameBytes > kMaxNameBytes) {
    why = "hello: its size does not add up (name of " + std::to_string(nameBytes) + " bytes)";
    return {};
  }
  if (radtan > 1) {
    why = "hello: radtan " + std::to_string(radtan) + " is neither 0 nor 1";
    return {};
  }
  if (receiverNonce != 0) {
    why = "hello: receiver_nonce is reserved (0)";
    return {};
  }
  if (h.sessionStartWall_ns > h.wall_ns) {
    why = "hello: its session starts after the hello was sent (session_start_wall_ns > wall_ns)";
    return {};
  }
  h.radtan = radtan == 1;
  h.name.assign(name.begin(), name.end());
  // A camera no device has would be allocated for (an undistortion map of
  // 65535x65535 is 17 GB) or divided by downstream: refused here, by name.
  why =
      cameraProblem(h.width, h.height, h.fx, h.fy, h.cx, h.cy, h.radtan ? &h.distortion : nullptr);
  if (why.empty() && !finite({h.distortion[0], h.distortion[1], h.distortion[2], h.distortion[3]}))
    why = "distortion is not finite";
  // 0 is allowed for both: an unknown frame rate, a sender without a gyroscope.
  if (why.empty() && h.frameRate_hz != 0) {
    if (const auto p = rateProblem(h.frameRate_hz, kMaxFrameRate_hz); !p.empty())
      why = "frame " + p;
  }
  if (why.empty() && h.gyroRate_hz != 0) {
    if (const auto p = rateProblem(h.gyroRate_hz, kMaxGyroRate_hz); !p.empty()) why = "gyro " + p;
  }
  const double norm = std::sqrt(h.start[0] * h.start[0] + h.start[1] * h.start[1] +
                                h.start[2] * h.start[2] + h.start[3] * h.start[3]);
  if (why.empty() && !(std::abs(norm - 1.0) <= 1e-6))
    why = "the start orientation is not a unit quaternion (norm " + std::to_string(norm) + ")";
  if (!why.empty()) {
    why = "hello: " + why;
    return {};
  }
  return h;
}

std::optional<Fragment> decodeFragment(Reader& r, std::string& why) {
  Fragment f;
  f.frameId = r.get<std::uint32_t>();
  f.index = r.get<std::uint16_t>();
  f.count = r.get<std::uint16_t>();
  f.totalBytes = r.get<std::uint32_t>();
  f.frameCrc = r.get<std::uint32_t>();
  f.offset = r.get<std::uint32_t>();
  f.capture_ns = r.get<std::int64_t>();
  f.data = r.getBytes(r.remaining());
  if (!r.ok() || f.count == 0 || f.index >= f.count || f.totalBytes == 0 ||
      f.totalBytes > kMaxFrameBytes || f.data.empty() ||
      static_cast<std::uint64_t>(f.offset) + f.data.size() > f.totalBytes ||
      static_cast<std::uint64_t>(f.count) * kMaxFragmentData < f.totalBytes) {
    why = "fragment: index " + std::to_string(f.index) + " of " + std::to_string(f.count) +
          ", offset " + std::to_string(f.offset) + " + " + std::to_string(f.data.size()) +
          " bytes of a " + std::to_string(f.totalBytes) + "-byte frame do not add up";
    return {};
  }
  return f;
}

// Why one reading's rates are not a gyroscope's (empty when they are).
std::string rateProblemOf(const GyroReading& reading) {
  static constexpr const char* kAxes[] = {"x", "y", "z"};
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const double v = reading.rate_rad_s[axis];
    if (!(std::abs(v) <= kMaxAngularRate_rad_s)) {
      char b[40];
      std::snprintf(b, sizeof b, "%.6g", v);
      return std::string("rate ") + kAxes[axis] + " " + b + " rad/s is not within +-" +
             std::to_string(static_cast<int>(kMaxAngularRate_rad_s));
    }
  }
  return {};
}

std::optional<GyroBatch> decodeGyro(Reader& r, std::string& why) {
  GyroBatch g;
  g.firstIndex = r.get<std::uint32_t>();
  const auto count = r.get<std::uint16_t>();
  const auto reserved = r.get<std::uint16_t>();
  if (!r.ok() || count == 0 || count > kMaxGyroPerBatch || reserved != 0 ||
      r.remaining() != count * kGyroSampleBytes) {
    why = "gyro batch: " + std::to_string(count) + " readings in " + std::to_string(r.remaining()) +
          " bytes (1.." + std::to_string(kMaxGyroPerBatch) + " of 32 bytes each, reserved 0)";
    return {};
  }
  g.readings.resize(count);
  for (std::size_t i = 0; i < g.readings.size(); ++i) {
    GyroReading& reading = g.readings[i];
    reading.t_ns = r.get<std::int64_t>();
    for (double& v : reading.rate_rad_s) v = r.getDouble();
    why = rateProblemOf(reading);
    if (i > 0 && why.empty() && reading.t_ns <= g.readings[i - 1].t_ns)
      why = "reading " + std::to_string(i) + " is not after the one before it";
    if (!why.empty()) {
      why = "gyro batch: " + why;
      return {};
    }
  }
  // Unsigned: the difference of two i64 times never overflows.
  const auto span_ns = static_cast<std::uint64_t>(g.readings.back().t_ns) -
                       static_cast<std::uint64_t>(g.readings.front().t_ns);
  if (span_ns > static_cast<std::uint64_t>(kMaxGyroBatchSpan_ns)) {
    why = "gyro batch: spans " + std::to_string(span_ns) + " ns, more than " +
          std::to_string(kMaxGyroBatchSpan_ns) + " ns";
    return {};
  }
  return g;
}

std::optional<Bye> decodeBye(Reader& r, std::string& why) {
  Bye b;
  b.framesSent = r.get<std::uint32_t>();
  b.gyroSent = r.get<std::uint32_t>();
  if (!r.ok() || r.remaining() != 0) {
    why = "bye: not 8 bytes";
    return {};
  }
  return b;
}

}  // namespace

Key boundKey(const Key& key, std::uint64_t nonce, std::uint32_t session) {
  std::vector<std::uint8_t> input = {'m', 'i', 'c', 'r', 'o', 's', 'n', 'a', 'p', '-', 'b', 'i', 'n', 'd'};
  for (int i = 0; i < 8; ++i) input.push_back(static_cast<std::uint8_t>(nonce >> (8 * i)));
  for (int i = 0; i < 4; ++i) input.push_back(static_cast<std::uint8_t>(session >> (8 * i)));
  const auto tag = tagOf(input, key);
  return Key{std::vector<std::uint8_t>(tag.begin(), tag.end())};
}

std::vector<std::uint8_t> encode(const Header& header, const Payload& payload, const Key& key) {
  std::vector<std::uint8_t> out;
  out.reserve(kMaxDatagramBytes);
  Writer w(out);
  const std::uint8_t flags = key.empty() ? 0 : kFlagAuthenticated;
  w.put(kMagic);
  w.put(kVersion);
  w.put(static_cast<std::uint8_t>(std::visit(
      [](const auto& p) {
        using T = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<T, Hello>) return MessageType::Hello;
        if constexpr (std::is_same_v<T, Fragment>) return MessageType::Fragment;
        if constexpr (std::is_same_v<T, GyroBatch>) return MessageType::Gyro;
        if constexpr (std::is_same_v<T, Bye>) return MessageType::Bye;
        if constexpr (std::is_same_v<T, Nack>) return MessageType::Nack;
        if constexpr (std::is_same_v<T, HelloAck>) return MessageType::HelloAck;
        if constexpr (std::is_same_v<T, Report>) return MessageType::Report;
        if constexpr (std::is_same_v<T, Parity>) return MessageType::Parity;
      },
      payload)));
  w.put(flags);
  w.put(std::uint8_t{0});
  w.put(header.session);
  w.put(header.sequence);
  w.put(header.sent_ns);
  w.put(std::uint16_t{0});  // payload length, patched below
  w.put(std::uint16_t{0});
  w.put(std::uint32_t{0});  // CRC, patched below
  std::visit([&](const auto& p) { encodePayload(w, p); }, payload);
  const std::size_t payloadBytes = out.size() - kHeaderBytes;
  if (payloadBytes > kMaxPayloadBytes) throw std::invalid_argument("datagram payload too large");
  out[24] = static_cast<std::uint8_t>(payloadBytes);
  out[25] = static_cast<std::uint8_t>(payloadBytes >> 8);
  const std::uint32_t c = datagramCrc(out);
  for (int i = 0; i < 4; ++i) out[kCrcOffset + i] = static_cast<std::uint8_t>(c >> (8 * i));
  if (!key.empty()) {
    const auto tag = tagOf(out, key);
    out.insert(out.end(), tag.begin(), tag.end());
  }
  return out;
}

std::vector<Fragment> fragment(std::span<const std::uint8_t> jpeg, std::uint32_t frameId,
                               std::int64_t capture_ns) {
  if (jpeg.empty() || jpeg.size() > kMaxFrameBytes) {
    throw std::invalid_argument("frame of " + std::to_string(jpeg.size()) +
                                " bytes: a frame has 1.." + std::to_string(kMaxFrameBytes));
  }
  const std::size_t count = (jpeg.size() + kMaxFragmentData - 1) / kMaxFragmentData;
  const std::uint32_t crc = crc32(jpeg);
  std::vector<Fragment> out(count);
  for (std::size_t i = 0; i < count; ++i) {
    Fragment& f = out[i];
    f.frameId = frameId;
    f.index = static_cast<std::uint16_t>(i);
    f.count = static_cast<std::uint16_t>(count);
    f.totalBytes = static_cast<std::uint32_t>(jpeg.size());
    f.frameCrc = crc;
    f.offset = static_cast<std::uint32_t>(i * kMaxFragmentData);
    f.capture_ns = capture_ns;
    f.data = jpeg.subspan(f.offset, std::min(kMaxFragmentData, jpeg.size() - f.offset));
  }
  return out;
}

Decoded decode(std::span<const std::uint8_t> datagram, const Key& key) {
  Decoded d;
  auto refuse = [&](Reject why) {
    d.reject = why;
    return d;
  };
  if (datagram.size() > kMaxDatagramBytes) return refuse(Reject::Oversize);
  if (datagram.size() < kHeaderBytes) return refuse(Reject::Truncated);
  Reader r(datagram);
  if (r.get<std::uint32_t>() != kMagic) return refuse(Reject::BadMagic);
  if (const auto version = r.get<std::uint8_t>(); version != kVersion) {
    d.detail = "protocol version " + std::to_string(version) + "; this receiver speaks version " +
               std::to_string(kVersion) + " (update the sender)";
    return refuse(Reject::BadVersion);
  }
  const auto type = r.get<std::uint8_t>();
  if (type < 1 || type > kMaxMessageType) return refuse(Reject::BadType);
  const auto flags = r.get<std::uint8_t>();
  const auto reserved8 = r.get<std::uint8_t>();
  Header h;
  h.type = static_cast<MessageType>(type);
  h.flags = flags;
  h.session = r.get<std::uint32_t>();
  h.sequence = r.get<std::uint32_t>();
  h.sent_ns = r.get<std::int64_t>();
  const auto payloadBytes = r.get<std::uint16_t>();
  const auto reserved16 = r.get<std::uint16_t>();
  const auto crc = r.get<std::uint32_t>();
  if ((flags & ~kFlagAuthenticated) != 0 || reserved8 != 0 || reserved16 != 0) {
    d.detail = "header: reserved bits set";
    return refuse(Reject::Malformed);
  }
  const bool tagged = (flags & kFlagAuthenticated) != 0;
  const std::size_t expected = kHeaderBytes + payloadBytes + (tagged ? kTagBytes : 0);
  if (datagram.size() < expected) return refuse(Reject::Truncated);
  if (datagram.size() > expected || payloadBytes > kMaxPayloadBytes)
    return refuse(Reject::Oversize);
  const auto signedPart = datagram.first(kHeaderBytes + payloadBytes);
  if (datagramCrc(signedPart) != crc) return refuse(Reject::BadChecksum);
  if (!key.empty() && !tagged) return refuse(Reject::Unauthenticated);
  if (tagged && !key.empty()) {
    const auto want = tagOf(signedPart, key);
    if (CRYPTO_memcmp(want.data(), datagram.data() + signedPart.size(), kTagBytes) != 0) {
      return refuse(Reject::BadTag);
    }
  }
  d.unverified = tagged && key.empty();
  Reader body(datagram.subspan(kHeaderBytes, payloadBytes));
  std::optional<Payload> payload;
  switch (h.type) {
    case MessageType::Hello:
      if (auto p = decodeHello(body, d.detail)) payload = std::move(*p);
      break;
    case MessageType::Fragment:
      if (auto p = decodeFragment(body, d.detail)) payload = *p;
      break;
    case MessageType::Gyro:
      if (auto p = decodeGyro(body, d.detail)) payload = std::move(*p);
      break;
    case MessageType::Bye:
      if (auto p = decodeBye(body, d.detail)) payload = *p;
      break;
    case MessageType::Nack:
      if (auto p = decodeNack(body, d.detail)) payload = std::move(*p);
      break;
    case MessageType::HelloAck:
      if (auto p = decodeHelloAck(body, d.detail)) payload = *p;
      break;
    case MessageType::Report:
      if (auto p = decodeReport(body, d.detail)) payload = *p;
      break;
    case MessageType::Parity:
      if (auto p = decodeParity(body, d.detail)) payload = *p;
      break;
  }
  if (!payload) return refuse(Reject::Malformed);
  d.message = Message{h, std::move(*payload)};
  return d;
}

}  // namespace microsnap::net
