// What a session's next frame ids and gyro readings may plausibly be.  Without
// a key anyone on the network can send a datagram of the session; one forged
// frame id or gyro index far ahead would make every later real item look
// stale.  So an item may run ahead of the session's highest accepted by a
// small window only; a bigger jump is refused (counted), unless a few
// consecutive refused items agree on it: then it is the stream's own (a real
// stream after a pause, or a receiver that joined late) and becomes the new
// base.  Between the real stream's items a lone forged one never gathers
// agreement.
#pragma once

#include <cstdint>
#include <optional>

namespace microsnap::net {

// Frame ids may run kFrameWindow ahead of the next expected one; a jump needs
// kFrameConfirm consecutive fragments within kFrameWindow of the first.
inline constexpr std::uint32_t kFrameWindow = 32;
inline constexpr int kFrameConfirm = 4;
// Gyro indices may run kGyroWindow readings ahead, times kGyroStep_ns after the
// last reading; a jump needs kGyroConfirm consecutive batches continuing each other.
inline constexpr std::uint32_t kGyroWindow = 256;
inline constexpr std::int64_t kGyroStep_ns = 2'000'000'000;
inline constexpr int kGyroConfirm = 3;

class FrameGate {
 public:
  enum class Verdict { Accept, Rebase, Refuse };
  // For a fragment of `frameId` when `next` is the lowest id not yet handed
  // on: Accept (within the window, or behind it: the reassembler calls that
  // stale), Rebase (a jump just confirmed: `base()` is its first id), Refuse.
  Verdict check(std::uint32_t frameId, std::uint64_t next);
  [[nodiscard]] std::uint64_t base() const { return base_; }
  void reset() { *this = FrameGate(); }

 private:
  std::optional<std::uint32_t> candidate_;
  int agreeing_ = 0;
  std::uint64_t base_ = 0;
};

class GyroGate {
 public:
  enum class Verdict { Accept, Rebase, Refuse };
  // For a batch whose first reading not yet seen by index is `index` at `t_ns`
  // and whose last is `lastIndex` at `last_ns`, given the next expected index
  // and the last accepted reading's time (none before the first).
  Verdict check(std::uint32_t index, std::int64_t t_ns, std::uint32_t lastIndex,
                std::int64_t last_ns, std::uint64_t next, std::optional<std::int64_t> lastTime_ns);
  void reset() { *this = GyroGate(); }

 private:
  struct Candidate {
    std::uint64_t nextIndex;
    std::int64_t last_ns;
  };
  std::optional<Candidate> candidate_;
  int agreeing_ = 0;
};

}  // namespace microsnap::net
