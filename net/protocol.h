// The microsnap stream protocol, version 3: what a handheld sender puts in
// each UDP datagram.  The byte layout is specified in docs/PROTOCOL.md; this
// header is its C++ side: the messages, an encoder per message type and one
// decoder that either returns a checked message or says why it refused.
//
// Every multi-byte field is little-endian.  A datagram is a 32-byte header,
// a payload, and (when authenticated) a 32-byte HMAC-SHA-256 tag; it never
// exceeds kMaxDatagramBytes, so WLAN paths need no IP fragmentation.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace microsnap::net {

inline constexpr std::uint32_t kMagic = 0x504E534D;  // "MSNP" on the wire
// Version 2 gave the hello the sender's real-time clock (replay defence for
// keyed streams); version 3 adds the receiver's answers (Nack, HelloAck,
// Report) and the sender's parity.  Other versions are refused.
inline constexpr std::uint8_t kVersion = 3;
inline constexpr std::size_t kHeaderBytes = 32;
inline constexpr std::size_t kTagBytes = 32;            // HMAC-SHA-256
inline constexpr std::size_t kMaxDatagramBytes = 1400;  // header + payload + tag
inline constexpr std::size_t kMaxPayloadBytes = kMaxDatagramBytes - kHeaderBytes - kTagBytes;
inline constexpr std::size_t kFragmentHeaderBytes = 28;
inline constexpr std::size_t kMaxFragmentData = kMaxPayloadBytes - kFragmentHeaderBytes;
inline constexpr std::size_t kGyroSampleBytes = 32;  // t_ns + three float64 rates
inline constexpr std::size_t kGyroBatchHeaderBytes = 8;
inline constexpr std::size_t kMaxGyroPerBatch =
    (kMaxPayloadBytes - kGyroBatchHeaderBytes) / kGyroSampleBytes;
inline constexpr std::uint32_t kMaxFrameBytes = 4u << 20;  // 4 MiB: a JPEG far larger is an error
inline constexpr std::size_t kMaxNameBytes = 64;

// Hello to Bye and Parity go from the sender to the receiver; Nack, HelloAck
// and Report are the receiver's answers, sent back to the address the
// session's datagrams come from.
enum class MessageType : std::uint8_t {
  Hello = 1, Fragment = 2, Gyro = 3, Bye = 4, Nack = 5, HelloAck = 6, Report = 7, Parity = 8
};
inline constexpr std::uint8_t kMaxMessageType = 8;
inline constexpr std::uint8_t kFlagAuthenticated = 0x01;

struct Header {
  MessageType type = MessageType::Hello;
  std::uint8_t flags = 0;
  std::uint32_t session = 0;   // chosen at random by the sender at start
  std::uint32_t sequence = 0;  // per session, +1 per datagram
  std::int64_t sent_ns = 0;    // sender's monotonic clock when sent
};

// Sent first and then once a second: who is sending and with what camera.
struct Hello {
  std::uint16_t width = 0, height = 0;  // pixels of the frames that follow
  double fx = 0, fy = 0, cx = 0, cy = 0;
  bool radtan = false;                      // radial-tangential distortion follows
  std::array<double, 4> distortion{};       // k1 k2 p1 p2 (zero when !radtan)
  // The radial k3 of OpenCV's 5-term model (a TUM RGB-D camera's): in-process
  // only, from a recording to the processing; never on the wire (a hello with
  // one is refused by the encoder: protocol 3 carries k1 k2 p1 p2).
  double k3 = 0;
  double frameRate_hz = 0;                  // nominal
  double gyroRate_hz = 0;                   // 0: this sender has no gyroscope
  std::int64_t origin_ns = 0;               // sender time at which `start` holds
  std::array<double, 4> start{1, 0, 0, 0};  // camera-to-world quaternion w x y z at origin_ns
  std::string name;                         // UTF-8, at most kMaxNameBytes
  // Stamped by the sender (Sender::hello), checked by a keyed receiver; not
  // part of what the stream is (sameStream ignores them): the sender's real-time
  // clock (UTC, ns since 1970) when this hello left, and when its session began.
  std::int64_t wall_ns = 0;
  std::int64_t sessionStartWall_ns = 0;
  bool operator==(const Hello&) const = default;
};

// Whether two hellos describe the same camera (size, intrinsics, distortion):
// frames of the one can go into a map built from the other.  (This and
// sameStream are inline: the processing uses them without the socket code.)
inline bool sameCamera(const Hello& a, const Hello& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy && a.radtan == b.radtan &&
         (!a.radtan || (a.distortion == b.distortion && a.k3 == b.k3));
}

// Whether two hellos describe the same stream (all but the clock stamps): a
// repeated one is a heartbeat.
inline bool sameStream(const Hello& a, const Hello& b) {
  Hello x = a;
  x.wall_ns = b.wall_ns;
  x.sessionStartWall_ns = b.sessionStartWall_ns;
  return x == b;
}

// One piece of one JPEG.  Fragments of a frame all carry the same frame id,
// count, total size, CRC and capture time; index i holds bytes
// [offset, offset + data.size()).
struct Fragment {
  std::uint32_t frameId = 0;
  std::uint16_t index = 0, count = 0;
  std::uint32_t totalBytes = 0;
  std::uint32_t frameCrc = 0;  // CRC-32 (IEEE) of the whole JPEG
  std::uint32_t offset = 0;
  std::int64_t capture_ns = 0;         // sender's clock at exposure
  std::span<const std::uint8_t> data;  // points into the datagram
};

struct GyroReading {
  std::int64_t t_ns = 0;
  std::array<double, 3> rate_rad_s{};  // camera frame: x right, y down, z forward
  bool operator==(const GyroReading&) const = default;
};

// Consecutive readings; firstIndex numbers them over the session so a lost
// batch shows as a jump.
struct GyroBatch {
  std::uint32_t firstIndex = 0;
  std::vector<GyroReading> readings;
};

// The sender's last word: what it sent, so the receiver can count the loss.
struct Bye {
  std::uint32_t framesSent = 0;
  std::uint32_t gyroSent = 0;
};

// The receiver's request to send a frame's fragments again: those it has not
// had, or (none named) every one, when no fragment of the frame arrived.  The
// header's session is the sender's; its sequence counts the receiver's answers.
struct Nack {
  std::uint32_t frameId = 0;
  std::vector<std::uint16_t> missing;  // fragment indices, strictly increasing
};
inline constexpr std::size_t kNackHeaderBytes = 8;
inline constexpr std::size_t kMaxNackIndices = (kMaxPayloadBytes - kNackHeaderBytes) / 2;

// The receiver's answer to a keyed session's hello: a random nonce of this
// receiver's, to which the sender binds the rest of its session (boundKey).
struct HelloAck {
  std::uint64_t nonce = 0;
};

// The receiver's report on the session, every kReportInterval_ns (receiver_core.h):
// counts since the session began, so a lost report loses nothing (the sender
// compares two).  The sender's rate control reads the loss and the delay.
struct Report {
  std::uint32_t expected = 0;  // datagrams the sequence numbers say were sent: highest - first + 1
  std::uint32_t gaps = 0;      // sequence numbers skipped when first seen: loss before any repair
  std::uint32_t framesComplete = 0, framesLost = 0;
  std::uint32_t fragmentsRebuilt = 0;  // from parity, without a round trip
  // Queueing delay, microseconds: the median over the last interval of
  // (arrival - sent_ns) less the least of it in the session (the clocks'
  // offset cancels; what remains grows when a queue on the path fills).
  std::uint32_t delay_us = 0;
};
inline constexpr std::size_t kReportBytes = 24;

// Reed-Solomon parity of one block of a frame's fragments (net/fec.h makes it
// and rebuilds from it).  A frame's fragments are taken in blocks of
// `blockSize` (the last block may hold fewer); any k of a k-fragment block's
// fragments and its parity rebuild the rest.  The frame fields are the
// fragments' own; the data is the block's shard length (shardBytes).
struct Parity {
  std::uint32_t frameId = 0;
  std::uint16_t count = 0;  // the frame's fragments
  std::uint32_t totalBytes = 0;
  std::uint32_t frameCrc = 0;
  std::int64_t capture_ns = 0;
  std::uint8_t blockSize = 0;  // 1..kMaxFecBlock
  std::uint16_t block = 0;     // fragments [block x blockSize, min(count, (block + 1) x blockSize))
  std::uint8_t index = 0;      // this parity shard of the block's
  std::uint8_t parityCount = 0;  // 1..blockSize
  std::span<const std::uint8_t> data;
};
inline constexpr std::size_t kParityHeaderBytes = 28;
inline constexpr std::size_t kMaxFecBlock = 64;
// The bytes a block's shards have: a full fragment's, or the frame's only
// (short) fragment's when the block is that fragment alone.
inline std::size_t shardBytes(std::uint32_t totalBytes, std::size_t blockSize, std::size_t block) {
  const std::size_t from = block * blockSize * kMaxFragmentData;
  return from >= totalBytes ? 0 : std::min<std::size_t>(kMaxFragmentData, totalBytes - from);
}

using Payload = std::variant<Hello, Fragment, GyroBatch, Bye, Nack, HelloAck, Report, Parity>;

struct Message {
  Header header;
  Payload payload;
};

// Why a datagram was refused; each cause has its own counter in the receiver.
enum class Reject : std::uint8_t {
  Truncated,  // shorter than its header says
  Oversize,   // longer than kMaxDatagramBytes, or than its header says
  BadMagic,
  BadVersion,
  BadType,
  BadChecksum,      // the datagram's CRC-32 does not match
  Unauthenticated,  // a key is set and the datagram carries no tag
  BadTag,           // the tag does not match the key
  Malformed,        // fields out of range or inconsistent
  kCount
};
const char* rejectName(Reject r);

// CRC-32 (IEEE 802.3, reflected, as zlib's crc32): crc32({}) = 0.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

// The pre-shared key for HMAC-SHA-256; an empty key means no authentication.
struct Key {
  std::vector<std::uint8_t> bytes;
  [[nodiscard]] bool empty() const { return bytes.empty(); }
};
inline constexpr std::size_t kMaxKeyFileBytes = 4096;
// Reads a key file: its bytes, one trailing newline removed.  Throws
// std::runtime_error naming the file when it cannot be read, is not a regular
// file (a directory, device or FIFO: refused without reading or blocking),
// holds more than kMaxKeyFileBytes or fewer than 16 bytes.
Key loadKeyFile(const std::string& path);

// The key a session's datagrams are tagged with once the sender has the
// receiver's nonce: HMAC-SHA-256(key, "microsnap-bind" | nonce | session).  A
// session captured and replayed to another receiver (or to this one after it
// restarted, with another nonce) no longer verifies.
Key boundKey(const Key& key, std::uint64_t nonce, std::uint32_t session);

// Builds one datagram.  With a non-empty key the tag is appended and the
// authenticated flag set.  Fragment data and batches must fit (see the
// kMax... constants); the encoder throws std::invalid_argument otherwise.
std::vector<std::uint8_t> encode(const Header& header, const Payload& payload, const Key& key);

// Splits a JPEG into fragments of at most kMaxFragmentData bytes.
std::vector<Fragment> fragment(std::span<const std::uint8_t> jpeg, std::uint32_t frameId,
                               std::int64_t capture_ns);

struct Decoded {
  std::optional<Message> message;  // set when accepted
  Reject reject = Reject::Malformed;
  bool unverified = false;  // carried a tag, but no key was set to check it
  std::string detail;       // Malformed: which field, and why ("hello: fx 1e+308 px is ...")
};
// Checks and parses a datagram.  A Fragment's data points into `datagram`.
// Never throws and never reads outside `datagram`.
Decoded decode(std::span<const std::uint8_t> datagram, const Key& key);

}  // namespace microsnap::net
