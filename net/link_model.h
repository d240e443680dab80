// A lossy link, for tests and benchmarks: what a WLAN does to the stream's
// datagrams.  Losses are random or come in bursts (a two-state Gilbert-Elliott
// chain: every datagram is lost in the bad state, none in the good, with the
// mean loss and the mean burst length asked for); datagrams are delayed, by a
// fixed delay plus uniform jitter, duplicated and reordered (held back past
// the ones after them).  Every fate follows from the seed, so a test or a
// benchmark run is repeatable.  LinkRelay (link_relay.h) puts one between a
// Sender and a receiver.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace microsnap::net {

struct LinkSpec {
  double loss = 0;        // mean fraction of datagrams lost, 0..kMaxLoss
  double burst = 1;       // mean run of losses, datagrams; 1: independent (runs of 1/(1-loss))
  double delay_ms = 0;    // one-way delay of every datagram
  double jitter_ms = 0;   // plus uniform [0, jitter)
  double duplicate = 0;   // fraction delivered twice
  double reorder = 0;     // fraction held back by reorderDelay_ms more than their delay
  double reorderDelay_ms = 5;
  std::uint32_t seed = 1;

  static constexpr double kMaxLoss = 0.9;
  static constexpr double kMaxBurst = 1000;
  static constexpr double kMaxDelay_ms = 10'000;  // any of the three delays
  // "loss=5%,burst=5,delay=20ms,jitter=5ms,dup=1%,reorder=1%,seed=7" (any
  // subset, any order; fractions as N% or 0.N); "none" is the perfect link.
  // Throws std::invalid_argument naming the key or value at fault.
  static LinkSpec parse(std::string_view text);
  // The same form, every key, for reports.
  [[nodiscard]] std::string toString() const;
};

class LinkModel {
 public:
  // Throws std::invalid_argument for a spec outside its bounds.
  explicit LinkModel(const LinkSpec& spec);

  // The next datagram's deliveries, each as its delay in ms after it was
  // sent: none when it is lost, two when it is duplicated.
  std::vector<double> next();

  struct Counts {
    std::uint64_t datagrams = 0, lost = 0, duplicated = 0, reordered = 0;
    std::uint64_t bursts = 0;  // runs of consecutive losses
  };
  [[nodiscard]] const Counts& counts() const { return counts_; }
  [[nodiscard]] const LinkSpec& spec() const { return spec_; }

 private:
  double delay();

  LinkSpec spec_;
  std::mt19937_64 rng_;
  double goodToBad_ = 0, badToGood_ = 1;  // the chain's transition probabilities
  bool bad_ = false, lastLost_ = false;
  Counts counts_;
};

}  // namespace microsnap::net
