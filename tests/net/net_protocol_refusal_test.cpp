// The datagram format: every way a datagram can be wrong is refused with its own cause.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "net/limits.h"
#include "net/protocol.h"
#include "net_protocol_test_support.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

constexpr std::size_t kCrcOffset = 28;            // the header's CRC-32 field
constexpr std::size_t kPayloadLengthOffset = 24;  // the header's payload length field

using protocol_test_support::keyOf;
using protocol_test_support::kKey;
using protocol_test_support::kNoKey;
using protocol_test_support::sampleFragment;
using protocol_test_support::sampleGyro;
using protocol_test_support::sampleHeader;
using protocol_test_support::sampleHello;
using protocol_test_support::samples;
using protocol_test_support::Samples;

const Key kOtherKey = keyOf("another key of another length!!");

void putLe32(Bytes& d, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) d[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// An unauthenticated datagram with `payload` in place of its own, its length
// and CRC made right again: how a buggy or hostile sender would build one.
Bytes withPayload(const Bytes& datagram, const Bytes& payload) {
  Bytes out(kHeaderBytes + payload.size());
  std::copy_n(datagram.begin(), kHeaderBytes, out.begin());
  std::copy(payload.begin(), payload.end(), out.begin() + kHeaderBytes);
  out[kPayloadLengthOffset] = static_cast<std::uint8_t>(payload.size());
  out[kPayloadLengthOffset + 1] = static_cast<std::uint8_t>(payload.size() >> 8);
  putLe32(out, kCrcOffset, 0);
  putLe32(out, kCrcOffset, crc32(out));
  return out;
}

// The datagram with its CRC recomputed (after a deliberate edit of the header).
Bytes resealed(Bytes datagram) {
  return withPayload(datagram, Bytes(datagram.begin() + kHeaderBytes, datagram.end()));
}

Reject rejectOf(const Bytes& datagram, const Key& key) {
  const Decoded d = decode(datagram, key);
  EXPECT_FALSE(d.message.has_value()) << "accepted, expected a refusal";
  return d.reject;
}

std::string causes(Reject r) {
  return rejectName(r);
}

TEST(NetProtocol, EveryShorterLengthIsTruncated) {
  const Samples s = samples();
  for (const Payload& p : s.payloads) {
    for (const Key* key : {&kNoKey, &kKey}) {
      const Bytes d = encode(sampleHeader(), p, *key);
      for (std::size_t n = 0; n < d.size(); ++n) {
        const Bytes cut(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(n));
        ASSERT_EQ(causes(rejectOf(cut, *key)), "truncated") << "length " << n << " of " << d.size();
      }
    }
  }
}

TEST(NetProtocol, LongerThanItsHeaderOrTheLimitIsOversize) {
  const Samples s = samples();
  for (const Payload& p : s.payloads) {
    Bytes d = encode(sampleHeader(), p, kNoKey);
    d.push_back(0);
    EXPECT_EQ(causes(rejectOf(d, kNoKey)), "oversize");
  }
  Bytes big = encode(sampleHeader(), s.payloads[0], kNoKey);
  big.resize(kMaxDatagramBytes + 1, 0);
  EXPECT_EQ(causes(rejectOf(big, kNoKey)), "oversize");
  // A header that claims more payload than the format allows, with that many bytes present.
  Bytes claims = withPayload(big, Bytes(kMaxDatagramBytes - kHeaderBytes, 0));
  EXPECT_EQ(claims.size(), kMaxDatagramBytes);
  EXPECT_EQ(causes(rejectOf(claims, kNoKey)), "oversize");
}

TEST(NetProtocol, WrongMagicVersionOrTypeIsNamed) {
  const Samples s = samples();
  const Bytes d = encode(sampleHeader(), s.payloads[3], kNoKey);
  for (std::size_t i = 0; i < 4; ++i) {
    Bytes bad = d;
    bad[i] ^= 0x20;
    EXPECT_EQ(causes(rejectOf(resealed(bad), kNoKey)), "bad_magic") << i;
  }
  for (std::uint8_t version : {0, 1, 2, 4, 255}) {
    Bytes bad = d;
    bad[4] = version;
    EXPECT_EQ(causes(rejectOf(resealed(bad), kNoKey)), "bad_version") << int(version);
  }
  Bytes v2 = d;
  v2[4] = 2;  // a sender of protocol version 2 (no answers, no parity): refused, and said so
  EXPECT_NE(decode(resealed(v2), kNoKey)
                .detail.find("protocol version 2; this receiver speaks version 3"),
            std::string::npos);
  for (std::uint8_t type : {0, 9, 255}) {  // 1..4 and 8 go to the receiver, 5..7 (answers) back
    Bytes bad = d;
    bad[5] = type;
    EXPECT_EQ(causes(rejectOf(resealed(bad), kNoKey)), "bad_type") << int(type);
  }
}

// What a single flipped bit must give, by the field it falls in: the header
// fields checked before the CRC name themselves, everything else is the CRC's.
std::string causeOfFlip(const Bytes& d, std::size_t byte, int bit) {
  const std::uint8_t flipped = static_cast<std::uint8_t>(d[byte] ^ (1u << bit));
  if (byte < 4) return "bad_magic";
  if (byte == 4) return "bad_version";
  if (byte == 5) return flipped >= 1 && flipped <= 6 ? "bad_checksum" : "bad_type";
  if (byte == 6) return bit == 0 ? "truncated" : "malformed";  // bit 0: "a tag follows"
  if (byte == 7 || byte == 26 || byte == 27) return "malformed";
  if (byte == kPayloadLengthOffset || byte == kPayloadLengthOffset + 1) {
    return (flipped > d[byte]) ? "truncated" : "oversize";
  }
  return "bad_checksum";
}

TEST(NetProtocol, EveryFlippedBitOfASmallDatagramIsRefusedByItsField) {
  const Bytes data(10, 0x5A);
  Fragment f = sampleFragment(data);
  for (const Payload& p : {Payload{Bye{3, 4}}, Payload{f}}) {
    const Bytes d = encode(sampleHeader(), p, kNoKey);
    int checksum = 0;
    for (std::size_t byte = 0; byte < d.size(); ++byte) {
      for (int bit = 0; bit < 8; ++bit) {
        Bytes bad = d;
        bad[byte] ^= static_cast<std::uint8_t>(1u << bit);
        const std::string want = causeOfFlip(d, byte, bit);
        ASSERT_EQ(causes(rejectOf(bad, kNoKey)), want) << "byte " << byte << " bit " << bit;
        checksum += want == "bad_checksum";
      }
    }
    // Session, sequence, time, CRC and the whole payload are the CRC's to guard.
    EXPECT_GE(checksum, static_cast<int>(8 * (d.size() - 12)));
  }
}

TEST(NetProtocol, EveryFlippedBitOfATagIsABadTag) {
  const Bytes d = encode(sampleHeader(), Bye{3, 4}, kKey);
  for (std::size_t byte = d.size() - kTagBytes; byte < d.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes bad = d;
      bad[byte] ^= static_cast<std::uint8_t>(1u << bit);
      ASSERT_EQ(causes(rejectOf(bad, kKey)), "bad_tag") << "byte " << byte << " bit " << bit;
    }
  }
}

TEST(NetProtocol, KeyedReceiverRefusesUntaggedAndWronglyTagged) {
  const Samples s = samples();
  for (const Payload& p : s.payloads) {
    EXPECT_EQ(causes(rejectOf(encode(sampleHeader(), p, kNoKey), kKey)), "unauthenticated");
    EXPECT_EQ(causes(rejectOf(encode(sampleHeader(), p, kOtherKey), kKey)), "bad_tag");
    EXPECT_EQ(causes(rejectOf(encode(sampleHeader(), p, kKey), kOtherKey)), "bad_tag");
  }
}

TEST(NetProtocol, HeaderReservedBitsAndUnknownFlagsAreMalformed) {
  const Bytes d = encode(sampleHeader(), Bye{1, 2}, kNoKey);
  for (std::size_t at : {6, 7, 26, 27}) {
    Bytes bad = d;
    bad[at] = at == 6 ? 0x02 : 0x01;
    EXPECT_EQ(causes(rejectOf(resealed(bad), kNoKey)), "malformed") << at;
  }
}

void expectFragmentMalformed(const Fragment& f, const std::string& what) {
  EXPECT_EQ(causes(rejectOf(encode(sampleHeader(), f, kKey), kKey)), "malformed") << what;
}

TEST(NetProtocol, FragmentFieldsOutOfRangeAreMalformed) {
  const Bytes data(100, 1);
  const Fragment good = sampleFragment(data);
  ASSERT_TRUE(decode(encode(sampleHeader(), good, kKey), kKey).message);
  Fragment f = good;
  f.index = f.count;
  expectFragmentMalformed(f, "index == count");
  f.index = 0xFFFF;
  expectFragmentMalformed(f, "index > count");
  f = good;
  f.count = 0;
  f.index = 0;
  expectFragmentMalformed(f, "count 0");
  f = good;
  f.totalBytes = kMaxFrameBytes + 1;
  f.count = 0xFFFF;
  expectFragmentMalformed(f, "totalBytes > kMaxFrameBytes");
  f = good;
  f.totalBytes = 0;
  expectFragmentMalformed(f, "totalBytes 0");
  f = good;
  f.offset = f.totalBytes - 99;
  expectFragmentMalformed(f, "data beyond totalBytes");
  f = good;
  f.totalBytes = static_cast<std::uint32_t>(f.count * kMaxFragmentData + 1);
  expectFragmentMalformed(f, "too few fragments for totalBytes");
  f = good;
  f.data = {};
  expectFragmentMalformed(f, "no data");
}

TEST(NetProtocol, GyroBatchOutOfOrderOrNotFiniteIsMalformed) {
  const auto refused = [](const GyroBatch& g) {
    return causes(rejectOf(encode(sampleHeader(), g, kKey), kKey));
  };
  GyroBatch g = sampleGyro(4);
  g.readings[2].t_ns = g.readings[1].t_ns;
  EXPECT_EQ(refused(g), "malformed") << "equal times";
  g = sampleGyro(4);
  std::swap(g.readings[0], g.readings[3]);
  EXPECT_EQ(refused(g), "malformed") << "times going back";
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    for (int axis = 0; axis < 3; ++axis) {
      g = sampleGyro(4);
      g.readings[1].rate_rad_s[axis] = bad;
      EXPECT_EQ(refused(g), "malformed") << "axis " << axis << " " << bad;
    }
  }
}

TEST(NetProtocol, GyroBatchCountMismatchIsMalformed) {
  const Bytes d = encode(sampleHeader(), sampleGyro(3), kNoKey);
  const Bytes payload(d.begin() + kHeaderBytes, d.end());
  Bytes zeroCount = payload;
  zeroCount[4] = zeroCount[5] = 0;
  EXPECT_EQ(causes(rejectOf(withPayload(d, zeroCount), kNoKey)), "malformed");
  Bytes moreCount = payload;
  moreCount[4] = 4;
  EXPECT_EQ(causes(rejectOf(withPayload(d, moreCount), kNoKey)), "malformed");
  Bytes reserved = payload;
  reserved[6] = 1;
  EXPECT_EQ(causes(rejectOf(withPayload(d, reserved), kNoKey)), "malformed");
  Bytes trailing = payload;
  trailing.push_back(0);
  EXPECT_EQ(causes(rejectOf(withPayload(d, trailing), kNoKey)), "malformed");
}

TEST(NetProtocol, HelloOutOfRangeIsMalformed) {
  const auto refused = [](const Hello& h) {
    return causes(rejectOf(encode(sampleHeader(), h, kKey), kKey));
  };
  Hello h = sampleHello();
  h.start = {1, 0.01, 0, 0};
  EXPECT_EQ(refused(h), "malformed") << "non-unit quaternion";
  h = sampleHello();
  h.start = {0, 0, 0, 0};
  EXPECT_EQ(refused(h), "malformed") << "zero quaternion";
  h = sampleHello();
  h.width = 0;
  EXPECT_EQ(refused(h), "malformed") << "width 0";
  h = sampleHello();
  h.fx = -1;
  EXPECT_EQ(refused(h), "malformed") << "negative fx";
  h = sampleHello();
  h.cy = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(refused(h), "malformed") << "NaN cy";
  h = sampleHello();
  h.gyroRate_hz = 1e6;
  EXPECT_EQ(refused(h), "malformed") << "absurd gyro rate";
  h = sampleHello();
  h.frameRate_hz = -30;
  EXPECT_EQ(refused(h), "malformed") << "negative frame rate";
}

// What a hostile hello can claim (issue 11, items 7 and 14): every value no
// camera has is refused at the decoder, with the field named, before anything
// downstream allocates an undistortion map for it or divides by it.
TEST(NetProtocol, HelloOfACameraNoDeviceHasIsMalformedAndNamed) {
  struct Case {
    const char* what;
    void (*edit)(Hello&);
    const char* named;
  };
  const Case cases[] = {
      {"65535x65535 with distortion", [](Hello& h) { h.width = h.height = 65535; }, "width"},
      {"4097 wide", [](Hello& h) { h.width = 4097; }, "width"},
      {"fx denormal", [](Hello& h) { h.fx = 4.9e-324; }, "fx"},
      {"fx 1e308", [](Hello& h) { h.fx = 1e308; }, "fx"},
      {"fy 0.5", [](Hello& h) { h.fy = 0.5; }, "fy"},
      {"cx 1e300", [](Hello& h) { h.cx = 1e300; }, "cx"},
      {"cy -1e300", [](Hello& h) { h.cy = -1e300; }, "cy"},
      {"k1 1e300", [](Hello& h) { h.distortion[0] = 1e300; }, "k1"},
      {"p2 -1e300", [](Hello& h) { h.distortion[3] = -1e300; }, "p2"},
      {"frame rate 1e300", [](Hello& h) { h.frameRate_hz = 1e300; }, "frame rate"},
      {"frame rate 1001", [](Hello& h) { h.frameRate_hz = 1001; }, "frame rate"},
      {"gyro rate 1e300", [](Hello& h) { h.gyroRate_hz = 1e300; }, "gyro rate"},
      {"gyro rate 10001", [](Hello& h) { h.gyroRate_hz = 10001; }, "gyro rate"},
      {"gyro rate denormal", [](Hello& h) { h.gyroRate_hz = 4.9e-324; }, "gyro rate"},
  };
  for (const Case& c : cases) {
    Hello h = sampleHello();
    c.edit(h);
    const Decoded d = decode(encode(sampleHeader(), h, kKey), kKey);
    EXPECT_FALSE(d.message) << c.what << " accepted";
    EXPECT_EQ(causes(d.reject), "malformed") << c.what;
    EXPECT_NE(d.detail.find(c.named), std::string::npos) << c.what << ": " << d.detail;
  }
}

TEST(NetProtocol, HelloAtTheBoundsAndWithUnknownRatesIsAccepted) {
  Hello h = sampleHello();
  h.frameRate_hz = 0;  // unknown
  h.gyroRate_hz = 0;   // no gyroscope
  EXPECT_TRUE(decode(encode(sampleHeader(), h, kKey), kKey).message);
  h.frameRate_hz = 1000;
  h.gyroRate_hz = 10000;
  EXPECT_TRUE(decode(encode(sampleHeader(), h, kKey), kKey).message);
  h = sampleHello();
  h.width = h.height = 4096;
  h.fx = h.fy = 2000;
  h.cx = h.cy = 2047.5;
  EXPECT_TRUE(decode(encode(sampleHeader(), h, kKey), kKey).message);
  h.radtan = false;
  h.distortion = {};
  h.width = 1;
  h.height = 1;
  h.fx = h.fy = 1;
  h.cx = h.cy = 0;
  EXPECT_TRUE(decode(encode(sampleHeader(), h, kKey), kKey).message) << "a 1x1 camera";
}

TEST(NetProtocol, GyroRatesBeyondAnyGyroscopeAreMalformed) {
  for (double bad : {1e300, -1e300, 100.001, -100.001, 1e9}) {
    for (int axis = 0; axis < 3; ++axis) {
      GyroBatch g = sampleGyro(4);
      g.readings[2].rate_rad_s[axis] = bad;
      const Decoded d = decode(encode(sampleHeader(), g, kKey), kKey);
      EXPECT_EQ(causes(d.reject), "malformed") << bad << " axis " << axis;
      EXPECT_NE(d.detail.find("rad/s"), std::string::npos) << d.detail;
    }
  }
  GyroBatch g = sampleGyro(4);
  g.readings[1].rate_rad_s = {100.0, -100.0, 0.0};  // 16 turns a second: still a reading
  EXPECT_TRUE(decode(encode(sampleHeader(), g, kKey), kKey).message);
}

TEST(NetProtocol, GyroBatchSpanningMoreThanASecondIsMalformed) {
  GyroBatch g = sampleGyro(2);
  g.readings[0].t_ns = 1;
  g.readings[1].t_ns = 9'000'000'000'000'000'000;
  Decoded d = decode(encode(sampleHeader(), g, kKey), kKey);
  EXPECT_EQ(causes(d.reject), "malformed") << "t = 1 and t = 9e18 ns";
  EXPECT_NE(d.detail.find("spans"), std::string::npos) << d.detail;
  g = sampleGyro(kMaxGyroPerBatch);  // 5 ms apart: 200 ms
  g.readings.back().t_ns = g.readings.front().t_ns + kMaxGyroBatchSpan_ns + 1;
  EXPECT_EQ(causes(decode(encode(sampleHeader(), g, kKey), kKey).reject), "malformed");
  g.readings.back().t_ns = g.readings.front().t_ns + kMaxGyroBatchSpan_ns;
  EXPECT_TRUE(decode(encode(sampleHeader(), g, kKey), kKey).message) << "exactly the span";
  g = sampleGyro(2);
  g.readings[0].t_ns = std::numeric_limits<std::int64_t>::min();
  g.readings[1].t_ns = std::numeric_limits<std::int64_t>::max();
  EXPECT_EQ(causes(decode(encode(sampleHeader(), g, kKey), kKey).reject), "malformed")
      << "a span that overflows";
}

// Version 2's hello: the sender's clock stamps travel (under the tag when
// keyed); the receiver nonce is reserved for the answer channel and must be 0.
TEST(NetProtocol, HelloClockStampsAndTheReservedNonce) {
  const Hello h = sampleHello();
  const Bytes d = encode(sampleHeader(), h, kKey);
  const Decoded back = decode(d, kKey);
  ASSERT_TRUE(back.message);
  EXPECT_EQ(std::get<Hello>(back.message->payload).wall_ns, h.wall_ns);
  EXPECT_EQ(std::get<Hello>(back.message->payload).sessionStartWall_ns, h.sessionStartWall_ns);
  const Bytes plain = encode(sampleHeader(), h, kNoKey);
  Bytes payload(plain.begin() + kHeaderBytes, plain.end());
  const std::size_t nonceAt = payload.size() - h.name.size() - 1 - 8;
  Bytes nonce = payload;
  nonce[nonceAt + 3] = 1;
  Decoded refused = decode(withPayload(plain, nonce), kNoKey);
  EXPECT_EQ(causes(refused.reject), "malformed");
  EXPECT_NE(refused.detail.find("receiver_nonce"), std::string::npos) << refused.detail;
  Hello late = h;
  late.sessionStartWall_ns = late.wall_ns + 1;
  refused = decode(encode(sampleHeader(), late, kNoKey), kNoKey);
  EXPECT_EQ(causes(refused.reject), "malformed") << "a session that starts after its hello";
  Hello stampsOnly = h;
  stampsOnly.wall_ns += 1000;
  EXPECT_TRUE(sameStream(h, stampsOnly)) << "a later heartbeat is the same stream";
  stampsOnly.fx += 1;
  EXPECT_FALSE(sameStream(h, stampsOnly));
}

TEST(NetProtocol, HelloAndByeWithWrongSizesAreMalformed) {
  const Bytes hello = encode(sampleHeader(), sampleHello(), kNoKey);
  Bytes payload(hello.begin() + kHeaderBytes, hello.end());
  const std::size_t radtanAt = 2 + 2 + 4 * 8;
  Bytes radtan = payload;
  radtan[radtanAt] = 2;
  EXPECT_EQ(causes(rejectOf(withPayload(hello, radtan), kNoKey)), "malformed") << "radtan 2";
  const std::size_t nameLengthAt = payload.size() - sampleHello().name.size() - 1;
  Bytes longName = payload;
  longName[nameLengthAt] = static_cast<std::uint8_t>(kMaxNameBytes + 1);
  longName.resize(nameLengthAt + 1 + kMaxNameBytes + 1, 'x');
  EXPECT_EQ(causes(rejectOf(withPayload(hello, longName), kNoKey)), "malformed") << "long name";
  Bytes shortName = payload;
  shortName.pop_back();
  EXPECT_EQ(causes(rejectOf(withPayload(hello, shortName), kNoKey)), "malformed") << "cut name";

  const Bytes bye = encode(sampleHeader(), Bye{1, 2}, kNoKey);
  Bytes byePayload(bye.begin() + kHeaderBytes, bye.end());
  byePayload.push_back(0);
  EXPECT_EQ(causes(rejectOf(withPayload(bye, byePayload), kNoKey)), "malformed") << "long bye";
  byePayload.resize(7);
  EXPECT_EQ(causes(rejectOf(withPayload(bye, byePayload), kNoKey)), "malformed") << "short bye";
}

}  // namespace
}  // namespace microsnap::net
