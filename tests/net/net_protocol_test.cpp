// The datagram format: what encode() writes, decode() gives back unchanged,
// and every way a datagram can be wrong is refused with its own cause.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "net/limits.h"
#include "net/protocol.h"
#include "test_errors.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

constexpr std::size_t kCrcOffset = 28;            // the header's CRC-32 field
constexpr std::size_t kPayloadLengthOffset = 24;  // the header's payload length field

Key keyOf(const std::string& text) {
  return Key{Bytes(text.begin(), text.end())};
}

const Key kNoKey{};
const Key kKey = keyOf("correct horse battery staple");
const Key kOtherKey = keyOf("another key of another length!!");

Header sampleHeader() {
  Header h;
  h.session = 0xA1B2C3D4;
  h.sequence = 77;
  h.sent_ns = 1'234'567'890'123;
  return h;
}

Hello sampleHello() {
  Hello h;
  h.width = 640;
  h.height = 480;
  h.fx = 525.5;
  h.fy = 526.25;
  h.cx = 319.5;
  h.cy = 239.5;
  h.radtan = true;
  h.distortion = {-0.28, 0.07, 1e-4, -2e-4};
  h.frameRate_hz = 30;
  h.gyroRate_hz = 200;
  h.origin_ns = 987'654'321;
  const double half = 0.3;  // a rotation of 0.6 rad about (1, 2, 2) / 3
  h.start = {std::cos(half), std::sin(half) / 3, 2 * std::sin(half) / 3, 2 * std::sin(half) / 3};
  h.name = "handheld \xC3\xA9";
  h.wall_ns = 1'765'000'000'123'456'789;
  h.sessionStartWall_ns = h.wall_ns - 42'000'000'000;
  return h;
}

GyroBatch sampleGyro(std::size_t readings) {
  GyroBatch g;
  g.firstIndex = 4000;
  for (std::size_t i = 0; i < readings; ++i) {
    const double x = static_cast<double>(i);
    g.readings.push_back({static_cast<std::int64_t>(1'000'000 + 5'000'000 * i),
                          {0.01 * x, -0.5 + 0.001 * x, std::sqrt(x + 2.0)}});
  }
  return g;
}

// A fragment whose data lives in `storage`.
Fragment sampleFragment(const Bytes& storage) {
  Fragment f;
  f.frameId = 12;
  f.index = 1;
  f.count = 3;
  f.totalBytes = static_cast<std::uint32_t>(2 * kMaxFragmentData + 10);
  f.frameCrc = 0xDEADBEEF;
  f.offset = static_cast<std::uint32_t>(kMaxFragmentData);
  f.capture_ns = 42'000'000;
  f.data = storage;
  return f;
}

using test::randomBytes;

bool bitwiseSameReading(const GyroReading& a, const GyroReading& b) {
  return a.t_ns == b.t_ns &&
         std::memcmp(a.rate_rad_s.data(), b.rate_rad_s.data(), sizeof(a.rate_rad_s)) == 0;
}

bool samePayload(const Payload& a, const Payload& b) {
  if (a.index() != b.index()) return false;
  if (const auto* h = std::get_if<Hello>(&a)) return *h == std::get<Hello>(b);
  if (const auto* f = std::get_if<Fragment>(&a)) {
    const auto& g = std::get<Fragment>(b);
    return f->frameId == g.frameId && f->index == g.index && f->count == g.count &&
           f->totalBytes == g.totalBytes && f->frameCrc == g.frameCrc && f->offset == g.offset &&
           f->capture_ns == g.capture_ns &&
           std::equal(f->data.begin(), f->data.end(), g.data.begin(), g.data.end());
  }
  if (const auto* x = std::get_if<GyroBatch>(&a)) {
    const auto& y = std::get<GyroBatch>(b);
    return x->firstIndex == y.firstIndex &&
           std::equal(x->readings.begin(), x->readings.end(), y.readings.begin(), y.readings.end(),
                      bitwiseSameReading);
  }
  const auto& x = std::get<Bye>(a);
  const auto& y = std::get<Bye>(b);
  return x.framesSent == y.framesSent && x.gyroSent == y.gyroSent;
}

bool sameHeader(const Header& a, const Header& b) {
  return a.type == b.type && a.session == b.session && a.sequence == b.sequence &&
         a.sent_ns == b.sent_ns;
}

MessageType typeOf(const Payload& p) {
  static constexpr MessageType kTypes[] = {MessageType::Hello, MessageType::Fragment,
                                           MessageType::Gyro, MessageType::Bye};
  return kTypes[p.index()];
}

// One message of each type; the fragment's data lives in the returned storage.
struct Samples {
  Bytes fragmentData;
  std::vector<Payload> payloads;
};
Samples samples() {
  Samples s;
  std::mt19937 rng(7);
  s.fragmentData = randomBytes(rng, 300);
  s.payloads = {sampleHello(), sampleFragment(s.fragmentData), sampleGyro(5), Bye{61, 1234}};
  return s;
}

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

TEST(NetProtocol, EveryMessageTypeRoundTripsWithAndWithoutKey) {
  const Samples s = samples();
  for (const Payload& p : s.payloads) {
    for (const Key* key : {&kNoKey, &kKey}) {
      const Bytes d = encode(sampleHeader(), p, *key);
      SCOPED_TRACE(std::string("type ") + std::to_string(p.index()) +
                   (key->empty() ? " no key" : " key"));
      ASSERT_LE(d.size(), kMaxDatagramBytes);
      const Decoded back = decode(d, *key);
      ASSERT_TRUE(back.message) << rejectName(back.reject);
      EXPECT_FALSE(back.unverified);
      Header want = sampleHeader();
      want.type = typeOf(p);
      EXPECT_TRUE(sameHeader(back.message->header, want));
      EXPECT_EQ(back.message->header.flags, key->empty() ? 0 : kFlagAuthenticated);
      EXPECT_TRUE(samePayload(back.message->payload, p));
    }
  }
}

TEST(NetProtocol, TaggedDatagramWithoutKeyIsAcceptedButUnverified) {
  const Samples s = samples();
  for (const Payload& p : s.payloads) {
    const Bytes plain = encode(sampleHeader(), p, kNoKey);
    const Bytes tagged = encode(sampleHeader(), p, kKey);
    EXPECT_EQ(tagged.size(), plain.size() + kTagBytes);
    const Decoded back = decode(tagged, kNoKey);
    ASSERT_TRUE(back.message) << rejectName(back.reject);
    EXPECT_TRUE(back.unverified);
    EXPECT_TRUE(samePayload(back.message->payload, p));
  }
}

TEST(NetProtocol, FragmentDataPointsIntoTheDatagram) {
  const Samples s = samples();
  const Bytes d = encode(sampleHeader(), s.payloads[1], kNoKey);
  const Decoded back = decode(d, kNoKey);
  ASSERT_TRUE(back.message);
  const auto& f = std::get<Fragment>(back.message->payload);
  EXPECT_GE(f.data.data(), d.data());
  EXPECT_LE(f.data.data() + f.data.size(), d.data() + d.size());
}

TEST(NetProtocol, LargestMessagesFitAndOneMoreIsRefusedByTheEncoder) {
  Bytes full(kMaxFragmentData, 0xAB);
  Fragment f = sampleFragment(full);
  EXPECT_EQ(encode(sampleHeader(), f, kKey).size(), kMaxDatagramBytes);
  Bytes over(kMaxFragmentData + 1, 0xAB);
  f.data = over;
  EXPECT_THROW(encode(sampleHeader(), f, kKey), std::invalid_argument);

  EXPECT_LE(encode(sampleHeader(), sampleGyro(kMaxGyroPerBatch), kKey).size(), kMaxDatagramBytes);
  EXPECT_THROW(encode(sampleHeader(), sampleGyro(kMaxGyroPerBatch + 1), kKey),
               std::invalid_argument);
  EXPECT_THROW(encode(sampleHeader(), sampleGyro(0), kKey), std::invalid_argument);

  Hello h = sampleHello();
  h.name.assign(kMaxNameBytes, 'n');
  const Decoded back = decode(encode(sampleHeader(), h, kKey), kKey);
  ASSERT_TRUE(back.message);
  EXPECT_EQ(std::get<Hello>(back.message->payload).name, h.name);
  h.name.push_back('n');
  EXPECT_THROW(encode(sampleHeader(), h, kKey), std::invalid_argument);
}

TEST(NetProtocol, FragmentsOfAFrameCoverItExactlyAndDecode) {
  std::mt19937 rng(11);
  for (std::size_t size :
       {std::size_t{1}, kMaxFragmentData, kMaxFragmentData + 1, std::size_t{110'000}}) {
    const Bytes jpeg = randomBytes(rng, size);
    const auto parts = fragment(jpeg, 9, 123);
    ASSERT_EQ(parts.size(), (size + kMaxFragmentData - 1) / kMaxFragmentData);
    Bytes joined;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const Fragment& f = parts[i];
      EXPECT_EQ(f.index, i);
      EXPECT_EQ(f.count, parts.size());
      EXPECT_EQ(f.offset, joined.size());
      EXPECT_EQ(f.totalBytes, size);
      EXPECT_EQ(f.frameCrc, crc32(jpeg));
      const Bytes d = encode(sampleHeader(), f, kKey);
      const Decoded back = decode(d, kKey);
      ASSERT_TRUE(back.message) << rejectName(back.reject);
      const auto& g = std::get<Fragment>(back.message->payload);
      joined.insert(joined.end(), g.data.begin(), g.data.end());
    }
    EXPECT_EQ(joined, jpeg);
  }
  EXPECT_THROW(fragment({}, 0, 0), std::invalid_argument);
  EXPECT_THROW(fragment(Bytes(kMaxFrameBytes + 1), 0, 0), std::invalid_argument);
}

TEST(NetProtocol, Crc32MatchesTheStandardCheckValueAndChains) {
  const std::string check = "123456789";
  const Bytes bytes(check.begin(), check.end());
  EXPECT_EQ(crc32(bytes), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
  std::mt19937 rng(3);
  const Bytes data = randomBytes(rng, 1000);
  for (std::size_t split : {0, 1, 17, 999, 1000}) {
    const std::span<const std::uint8_t> all(data);
    EXPECT_EQ(crc32(all.subspan(split), crc32(all.first(split))), crc32(all)) << split;
  }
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
  for (std::uint8_t version : {0, 1, 3, 255}) {
    Bytes bad = d;
    bad[4] = version;
    EXPECT_EQ(causes(rejectOf(resealed(bad), kNoKey)), "bad_version") << int(version);
  }
  Bytes v1 = d;
  v1[4] = 1;  // a sender of protocol version 1: refused, and said so
  EXPECT_NE(decode(resealed(v1), kNoKey)
                .detail.find("protocol version 1; this receiver speaks version 2"),
            std::string::npos);
  for (std::uint8_t type : {0, 5, 255}) {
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
  if (byte == 5) return flipped >= 1 && flipped <= 4 ? "bad_checksum" : "bad_type";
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

class KeyFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("microsnap_key_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& content) {
    const auto path = dir_ / name;
    std::ofstream(path, std::ios::binary) << content;
    return path.string();
  }
  std::filesystem::path dir_;
};

std::string messageOf(const std::string& path) {
  return test::messageOf<std::runtime_error>([&] { loadKeyFile(path); });
}

TEST_F(KeyFile, MissingFileIsNamed) {
  const std::string path = (dir_ / "no-such.key").string();
  const std::string message = messageOf(path);
  EXPECT_NE(message.find(path), std::string::npos) << message;
}

TEST_F(KeyFile, ShortKeyIsNamedWithItsLength) {
  const std::string path = write("short.key", std::string(15, 'k') + "\n");
  const std::string message = messageOf(path);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("15"), std::string::npos) << message;
  EXPECT_NE(messageOf(write("empty.key", "")).find("empty.key"), std::string::npos);
}

TEST_F(KeyFile, OneTrailingNewlineIsNotPartOfTheKey) {
  const std::string secret = "0123456789abcdef";
  EXPECT_EQ(loadKeyFile(write("lf.key", secret + "\n")).bytes, Bytes(secret.begin(), secret.end()));
  EXPECT_EQ(loadKeyFile(write("crlf.key", secret + "\r\n")).bytes,
            Bytes(secret.begin(), secret.end()));
  std::string binary(20, '\0');
  binary[3] = '\n';
  binary[19] = '\xFF';
  EXPECT_EQ(loadKeyFile(write("binary.key", binary)).bytes, Bytes(binary.begin(), binary.end()));
}

// What a key file must be (issue 11, item 15): a small regular file.  Anything
// else is refused at once with the file named, never read without end (a
// device), blocked on (a FIFO without a writer) or slurped whole (100 MB).
std::string keyFileMessage(const std::string& path) {
  const std::string message = messageOf(path);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  return message;
}

TEST_F(KeyFile, ADirectoryIsNamed) {
  const std::string path = (dir_ / "keys").string();
  std::filesystem::create_directories(path);
  EXPECT_NE(keyFileMessage(path).find("directory"), std::string::npos);
}

TEST_F(KeyFile, ADeviceIsNotAKeyFile) {
  EXPECT_NE(keyFileMessage("/dev/zero").find("not a regular file"), std::string::npos);
  EXPECT_NE(keyFileMessage("/dev/null").find("not a regular file"), std::string::npos);
}

TEST_F(KeyFile, AFifoIsRefusedWithoutWaitingForAWriter) {
  const std::string path = (dir_ / "key.fifo").string();
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  EXPECT_NE(keyFileMessage(path).find("not a regular file"), std::string::npos);
}

TEST_F(KeyFile, AHundredMegabyteFileIsTooLarge) {
  const std::string path = write("big.key", "");
  std::filesystem::resize_file(path, 100'000'000);  // sparse: costs no disk
  const std::string message = keyFileMessage(path);
  EXPECT_NE(message.find("100000000 bytes"), std::string::npos) << message;
  EXPECT_NE(message.find("4096"), std::string::npos) << message;
  const std::string largest = write("largest.key", std::string(kMaxKeyFileBytes, 'k'));
  EXPECT_EQ(loadKeyFile(largest).bytes.size(), kMaxKeyFileBytes);
}

// What an accepted message must satisfy whatever the bytes were.
void expectConsistent(const Message& m, const Bytes& datagram) {
  ASSERT_EQ(m.header.type, typeOf(m.payload));
  if (const auto* f = std::get_if<Fragment>(&m.payload)) {
    EXPECT_LT(f->index, f->count);
    EXPECT_LE(f->totalBytes, kMaxFrameBytes);
    EXPECT_FALSE(f->data.empty());
    EXPECT_LE(std::uint64_t{f->offset} + f->data.size(), f->totalBytes);
    EXPECT_GE(f->data.data(), datagram.data());
    EXPECT_LE(f->data.data() + f->data.size(), datagram.data() + datagram.size());
  } else if (const auto* g = std::get_if<GyroBatch>(&m.payload)) {
    ASSERT_FALSE(g->readings.empty());
    EXPECT_LE(g->readings.size(), kMaxGyroPerBatch);
    for (std::size_t i = 0; i < g->readings.size(); ++i) {
      for (double v : g->readings[i].rate_rad_s) EXPECT_TRUE(std::isfinite(v));
      if (i > 0) {
        EXPECT_GT(g->readings[i].t_ns, g->readings[i - 1].t_ns);
      }
    }
  } else if (const auto* h = std::get_if<Hello>(&m.payload)) {
    EXPECT_GT(h->width, 0);
    EXPECT_LE(h->name.size(), kMaxNameBytes);
    double norm2 = 0;
    for (double q : h->start) norm2 += q * q;
    const double norm = std::sqrt(norm2);
    EXPECT_NEAR(norm, 1.0, 1e-6);
  }
}

// A few bytes changed, sometimes a few added or taken away.
Bytes mutated(const Bytes& original, std::mt19937& rng) {
  Bytes m = original;
  std::uniform_int_distribution<int> changes(1, 8), byte(0, 255), kind(0, 9);
  const int k = kind(rng);
  if (k == 0) m.resize(std::uniform_int_distribution<std::size_t>(0, m.size() - 1)(rng));
  if (k == 1) m.push_back(static_cast<std::uint8_t>(byte(rng)));
  for (int n = changes(rng); n > 0 && !m.empty(); --n) {
    const std::size_t at = std::uniform_int_distribution<std::size_t>(0, m.size() - 1)(rng);
    m[at] = static_cast<std::uint8_t>(m[at] ^ std::uniform_int_distribution<int>(1, 255)(rng));
  }
  return m;
}

TEST(NetProtocol, HundredThousandRandomDatagramsAreAcceptedConsistentlyOrRefused) {
  std::mt19937 rng(20240601);
  int acceptedRandom = 0;
  for (int i = 0; i < 50'000; ++i) {
    const Bytes d = randomBytes(rng, std::uniform_int_distribution<std::size_t>(0, 2000)(rng));
    const Decoded back = decode(d, i % 2 ? kKey : kNoKey);
    if (back.message) {
      ++acceptedRandom;
      expectConsistent(*back.message, d);
    } else {
      ASSERT_LT(back.reject, Reject::kCount);
    }
  }
  const Samples s = samples();
  struct Original {
    Bytes datagram;
    const Key* key;
  };
  std::vector<Original> originals;
  for (const Payload& p : s.payloads) {
    originals.push_back({encode(sampleHeader(), p, kNoKey), &kNoKey});
    originals.push_back({encode(sampleHeader(), p, kKey), &kKey});
    originals.push_back({encode(sampleHeader(), p, kKey), &kNoKey});  // tag unchecked
  }
  int acceptedMutants = 0, acceptedKeyedMutants = 0;
  for (int i = 0; i < 50'000; ++i) {
    const Original& o = originals[static_cast<std::size_t>(i) % originals.size()];
    const Bytes d = mutated(o.datagram, rng);
    const Decoded back = decode(d, *o.key);
    if (!back.message) {
      ASSERT_LT(back.reject, Reject::kCount);
      continue;
    }
    ++acceptedMutants;
    acceptedKeyedMutants += o.key->empty() ? 0 : 1;
    expectConsistent(*back.message, d);
    // Only the unchecked tag can change unseen: the message itself is the original's.
    const Decoded want = decode(o.datagram, *o.key);
    EXPECT_TRUE(sameHeader(back.message->header, want.message->header));
    EXPECT_TRUE(samePayload(back.message->payload, want.message->payload));
  }
  EXPECT_EQ(acceptedRandom, 0);
  EXPECT_EQ(acceptedKeyedMutants, 0);
  std::cout << "random datagrams accepted: " << acceptedRandom
            << "; mutants accepted: " << acceptedMutants
            << " (all with only an unchecked tag changed)\n";
}

}  // namespace
}  // namespace microsnap::net
