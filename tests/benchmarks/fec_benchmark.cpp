// Google Benchmark for the parity of a frame (net/fec.h): encoding a frame of
// the design point's size, and rebuilding a block that lost all it can.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "net/fec.h"

namespace {

std::vector<std::uint8_t> frameOf(std::size_t n) {
  std::mt19937 rng(1);
  std::vector<std::uint8_t> bytes(n);
  for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
  return bytes;
}

// A 110 kB frame (85 fragments, blocks of 32) at the parity of 20% loss (45%).
void BM_MakeParity(benchmark::State& state) {
  const auto jpeg = frameOf(110'000);
  const double ratio = static_cast<double>(state.range(0)) / 100.0;
  for (auto _ : state) {
    auto shards = microsnap::net::makeParity(jpeg, 0, 0, ratio, 32);
    benchmark::DoNotOptimize(shards.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * jpeg.size()));
}
BENCHMARK(BM_MakeParity)->Arg(10)->Arg(45)->Unit(benchmark::kMicrosecond);

// A block of 32 that lost as many fragments as it has parity (15 of 32 + 15).
void BM_RebuildBlock(benchmark::State& state) {
  const auto jpeg = frameOf(32 * 1308);
  const auto parity = microsnap::net::makeParity(jpeg, 0, 0, 0.45, 32);
  std::vector<std::vector<std::uint8_t>> shards;
  for (const auto& p : parity) shards.push_back(p.bytes);
  for (auto _ : state) {
    std::vector<std::vector<std::uint8_t>> data(32);
    for (std::size_t i = 15; i < 32; ++i) {
      data[i].assign(jpeg.begin() + static_cast<std::ptrdiff_t>(i * 1308),
                     jpeg.begin() + static_cast<std::ptrdiff_t>((i + 1) * 1308));
    }
    benchmark::DoNotOptimize(microsnap::net::rebuildBlock(data, shards, 1308));
  }
}
BENCHMARK(BM_RebuildBlock)->Unit(benchmark::kMicrosecond);

}  // namespace
