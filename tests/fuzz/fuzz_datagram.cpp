// Any bytes through decode() (with and without a key), and accepted fragments
// through a Reassembler: decode must never crash, read outside the datagram
// or accept something inconsistent; a frame handed on must be whole and match
// its CRC.  Random bytes rarely carry a right CRC-32, so each input is also
// tried with its CRC made right, as a buggy but honest sender would send it;
// that takes the fuzzer into the payload parsers and the reassembler.
//
// The input is (1) one datagram, and (2) a sequence of datagrams, each
// prefixed by its length (two bytes, little-endian), fed in order to one
// Reassembler.
//
// Seed corpus: MICROSNAP_FUZZ_WRITE_SEEDS=DIR fuzz_datagram -runs=0 writes a
// few valid datagrams of each type, and sequences of fragments, into DIR.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "net/fec.h"
#include "net/limits.h"
#include "net/protocol.h"
#include "net/reassembler.h"

namespace {

namespace net = microsnap::net;

void check(bool ok) {
  if (!ok) __builtin_trap();
}

const net::Key& testKey() {
  static const net::Key key{std::vector<std::uint8_t>(32, 0x5C)};
  return key;
}

// What an accepted message promises, whatever the bytes were.
void checkAccepted(const net::Message& m, std::span<const std::uint8_t> datagram) {
  if (const auto* f = std::get_if<net::Fragment>(&m.payload)) {
    check(m.header.type == net::MessageType::Fragment);
    check(f->index < f->count && f->totalBytes <= net::kMaxFrameBytes && !f->data.empty());
    check(std::uint64_t{f->offset} + f->data.size() <= f->totalBytes);
    check(f->data.data() >= datagram.data() &&
          f->data.data() + f->data.size() <= datagram.data() + datagram.size());
  } else if (const auto* g = std::get_if<net::GyroBatch>(&m.payload)) {
    check(m.header.type == net::MessageType::Gyro);
    check(!g->readings.empty() && g->readings.size() <= net::kMaxGyroPerBatch);
    for (std::size_t i = 0; i < g->readings.size(); ++i) {
      for (double v : g->readings[i].rate_rad_s) check(std::abs(v) <= net::kMaxAngularRate_rad_s);
      if (i > 0) check(g->readings[i].t_ns > g->readings[i - 1].t_ns);
    }
    check(static_cast<std::uint64_t>(g->readings.back().t_ns) -
              static_cast<std::uint64_t>(g->readings.front().t_ns) <=
          static_cast<std::uint64_t>(net::kMaxGyroBatchSpan_ns));
  } else if (const auto* h = std::get_if<net::Hello>(&m.payload)) {
    check(m.header.type == net::MessageType::Hello);
    check(h->width > 0 && h->height > 0 && h->name.size() <= net::kMaxNameBytes);
    // A camera and rates some device could have: nothing downstream sizes or divides by more.
    check(net::cameraProblem(h->width, h->height, h->fx, h->fy, h->cx, h->cy,
                             h->radtan ? &h->distortion : nullptr)
              .empty());
    check(h->frameRate_hz == 0 || net::rateProblem(h->frameRate_hz, net::kMaxFrameRate_hz).empty());
    check(h->gyroRate_hz == 0 || net::rateProblem(h->gyroRate_hz, net::kMaxGyroRate_hz).empty());
    check(h->sessionStartWall_ns <= h->wall_ns);
  } else if (const auto* n = std::get_if<net::Nack>(&m.payload)) {
    check(m.header.type == net::MessageType::Nack);
    check(n->missing.size() <= net::kMaxNackIndices);
    for (std::size_t i = 1; i < n->missing.size(); ++i) check(n->missing[i] > n->missing[i - 1]);
  } else if (const auto* a = std::get_if<net::HelloAck>(&m.payload)) {
    check(m.header.type == net::MessageType::HelloAck);
    check(a->nonce != 0);
  } else if (const auto* r = std::get_if<net::Report>(&m.payload)) {
    check(m.header.type == net::MessageType::Report);
    check(r->gaps <= r->expected);
  } else if (const auto* q = std::get_if<net::Parity>(&m.payload)) {
    // A shard of one block of a frame laid out as fragment() lays it, of the block's length.
    check(m.header.type == net::MessageType::Parity);
    check(q->totalBytes > 0 && q->totalBytes <= net::kMaxFrameBytes);
    check(q->count == (q->totalBytes + net::kMaxFragmentData - 1) / net::kMaxFragmentData);
    check(q->blockSize > 0 && q->blockSize <= net::kMaxFecBlock);
    check(std::size_t{q->block} * q->blockSize < q->count);
    check(q->index < q->parityCount &&
          q->parityCount <= std::min<std::size_t>(q->blockSize, q->count - std::size_t{q->block} * q->blockSize));
    check(q->data.size() == net::shardBytes(q->totalBytes, q->blockSize, q->block));
    check(q->data.data() >= datagram.data() &&
          q->data.data() + q->data.size() <= datagram.data() + datagram.size());
  } else {
    check(m.header.type == net::MessageType::Bye);
  }
}

net::Decoded decodeChecked(std::span<const std::uint8_t> datagram, const net::Key& key) {
  net::Decoded d = net::decode(datagram, key);
  if (d.message) {
    checkAccepted(*d.message, datagram);
  } else {
    check(d.reject < net::Reject::kCount);
  }
  return d;
}

// The datagram with the CRC its header and payload call for (when it has a header).
std::vector<std::uint8_t> withRightCrc(std::span<const std::uint8_t> datagram) {
  std::vector<std::uint8_t> d(datagram.begin(), datagram.end());
  if (d.size() < net::kHeaderBytes) return d;
  const std::size_t payload = d[24] | (std::size_t{d[25]} << 8);
  const std::size_t signedBytes = std::min(d.size(), net::kHeaderBytes + payload);
  for (std::size_t i = 28; i < 32; ++i) d[i] = 0;
  const std::uint32_t crc = net::crc32(std::span(d).first(signedBytes));
  for (std::size_t i = 0; i < 4; ++i) d[28 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  return d;
}

void reassemble(std::span<const std::uint8_t> input) {
  // A hold, as a receiver with answers has: complete frames wait for older ones.
  net::Reassembler r({4, 1'000'000, 500'000});
  std::set<std::uint32_t> claimed;  // every frame CRC a fragment or parity shard claimed
  std::int64_t now_ns = 0;
  while (input.size() >= 2) {
    const std::size_t n =
        std::min<std::size_t>(input[0] | (std::size_t{input[1]} << 8), input.size() - 2);
    const auto datagram = withRightCrc(input.subspan(2, n));
    input = input.subspan(2 + n);
    now_ns += 100'000;  // ten datagrams a millisecond: the timeout comes into play
    const net::Decoded d = decodeChecked(datagram, {});
    // Fragments and parity: whatever they claim, a frame handed on is whole
    // and matches its CRC.
    std::vector<net::FrameItem> ready;
    if (const auto* f = d.message ? std::get_if<net::Fragment>(&d.message->payload) : nullptr) {
      claimed.insert(f->frameCrc);
      ready = r.add(*f, now_ns);
    } else if (const auto* q = d.message ? std::get_if<net::Parity>(&d.message->payload) : nullptr) {
      claimed.insert(q->frameCrc);
      ready = r.add(*q, now_ns);
    }
    for (const net::FrameItem& frame : ready) check(claimed.contains(net::crc32(frame.bytes)));
  }
  check(r.inFlight() <= 4);
}

void write(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
}

void appendPrefixed(std::vector<std::uint8_t>& sequence, const std::vector<std::uint8_t>& d) {
  sequence.push_back(static_cast<std::uint8_t>(d.size()));
  sequence.push_back(static_cast<std::uint8_t>(d.size() >> 8));
  sequence.insert(sequence.end(), d.begin(), d.end());
}

void writeSeeds(const std::string& dir) {
  net::Header h;
  h.session = 0x1234;
  net::Hello hello;
  hello.width = 640;
  hello.height = 480;
  hello.fx = hello.fy = 500;
  hello.cx = 320;
  hello.cy = 240;
  hello.frameRate_hz = 30;
  hello.gyroRate_hz = 200;
  hello.name = "seed";
  hello.wall_ns = 1'800'000'000'000'000'000;
  hello.sessionStartWall_ns = hello.wall_ns - 5'000'000'000;
  net::GyroBatch gyro{7, {{1000, {0.1, 0.2, 0.3}}, {6000, {0.0, -0.1, 0.5}}}};
  std::vector<std::uint8_t> jpeg(3000);
  for (std::size_t i = 0; i < jpeg.size(); ++i) jpeg[i] = static_cast<std::uint8_t>(i * 31 + 7);
  const auto fragments = net::fragment(jpeg, 3, 99);
  const auto parity = net::makeParity(jpeg, 3, 99, 0.5, 2);  // blocks of 2 fragments, 1 shard each
  for (const net::Key* key : {&testKey(), static_cast<const net::Key*>(nullptr)}) {
    const net::Key none;
    const net::Key& k = key ? *key : none;
    const std::string tag = key ? "keyed_" : "plain_";
    write(dir + "/" + tag + "hello", net::encode(h, hello, k));
    write(dir + "/" + tag + "fragment", net::encode(h, fragments[1], k));
    write(dir + "/" + tag + "gyro", net::encode(h, gyro, k));
    write(dir + "/" + tag + "bye", net::encode(h, net::Bye{4, 9}, k));
    write(dir + "/" + tag + "parity", net::encode(h, parity[0].view(), k));
    write(dir + "/" + tag + "report", net::encode(h, net::Report{900, 40, 28, 1, 12, 3000}, k));
    write(dir + "/" + tag + "nack", net::encode(h, net::Nack{3, {0, 2}}, k));
    write(dir + "/" + tag + "hello_ack", net::encode(h, net::HelloAck{77}, k));
  }
  // Sequences for the reassembler: the frame in order, reversed, with a duplicate.
  std::vector<std::uint8_t> inOrder, reversed;
  for (std::size_t i = 0; i < fragments.size(); ++i) {
    appendPrefixed(inOrder, net::encode(h, fragments[i], {}));
    appendPrefixed(reversed, net::encode(h, fragments[fragments.size() - 1 - i], {}));
  }
  appendPrefixed(reversed, net::encode(h, fragments[0], {}));
  // Parity instead of a lost fragment of each block.
  std::vector<std::uint8_t> rebuilt;
  for (std::size_t i = 1; i < fragments.size(); i += 2) {
    appendPrefixed(rebuilt, net::encode(h, fragments[i], {}));
  }
  for (const auto& shard : parity) appendPrefixed(rebuilt, net::encode(h, shard.view(), {}));
  write(dir + "/sequence_rebuilt_from_parity", rebuilt);
  write(dir + "/sequence_in_order", inOrder);
  write(dir + "/sequence_reversed_duplicate", reversed);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* dir = std::getenv("MICROSNAP_FUZZ_WRITE_SEEDS")) writeSeeds(dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> input(data, data + size);  // exact size: ASan sees overreads
  decodeChecked(input, {});
  decodeChecked(input, testKey());
  decodeChecked(withRightCrc(input), {});
  reassemble(input);
  return 0;
}
