// The datagram format: decode() gives back what encode() wrote, and random bytes stay harmless.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "net/protocol.h"
#include "net_protocol_test_support.h"
#include "test_streams.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

using protocol_test_support::kKey;
using protocol_test_support::kNoKey;
using protocol_test_support::sampleFragment;
using protocol_test_support::sampleGyro;
using protocol_test_support::sampleHeader;
using protocol_test_support::sampleHello;
using protocol_test_support::samples;
using protocol_test_support::Samples;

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
