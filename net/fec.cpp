#include "net/fec.h"

#include <isa-l/erasure_code.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace microsnap::net {

namespace {

// Rows k .. k + m - 1 of the Cauchy matrix are parity; row k + j does not
// depend on m, so a receiver needs no more than the shard's index.
std::vector<unsigned char> cauchy(std::size_t k, std::size_t m) {
  std::vector<unsigned char> a((k + m) * k);
  gf_gen_cauchy1_matrix(a.data(), static_cast<int>(k + m), static_cast<int>(k));
  return a;
}

// out[i] = rows[i] . in, over `length` bytes: ISA-L's vectorised dot products.
void multiply(const std::vector<unsigned char>& rows, std::size_t k,
              std::vector<unsigned char*>& in, std::vector<unsigned char*>& out,
              std::size_t length) {
  std::vector<unsigned char> tables(32 * k * out.size());
  ec_init_tables(static_cast<int>(k), static_cast<int>(out.size()),
                 const_cast<unsigned char*>(rows.data()), tables.data());
  ec_encode_data(static_cast<int>(length), static_cast<int>(k), static_cast<int>(out.size()),
                 tables.data(), in.data(), out.data());
}

}  // namespace

std::size_t parityCountFor(std::size_t k, double ratio) {
  if (!(ratio > 0) || k == 0) return 0;
  const double m = std::ceil(std::min(1.0, ratio) * static_cast<double>(k) - 1e-9);
  return std::clamp<std::size_t>(static_cast<std::size_t>(m), 1, k);
}

std::vector<ParityShard> makeParity(std::span<const std::uint8_t> jpeg, std::uint32_t frameId,
                                    std::int64_t capture_ns, double ratio, std::size_t blockSize) {
  return makeParity(fragment(jpeg, frameId, capture_ns), ratio, blockSize);
}

std::vector<ParityShard> makeParity(std::span<const Fragment> fragments, double ratio,
                                    std::size_t blockSize) {
  if (blockSize == 0 || blockSize > kMaxFecBlock) {
    throw std::invalid_argument("parity: blocks of 1.." + std::to_string(kMaxFecBlock) +
                                " fragments");
  }
  const std::size_t count = fragments.size();
  if (count == 0 || fragments[0].count != count) {
    throw std::invalid_argument("parity: of all of a frame's fragments");
  }
  const std::uint32_t frameId = fragments[0].frameId;
  const std::int64_t capture_ns = fragments[0].capture_ns;
  std::vector<ParityShard> out;
  for (std::size_t block = 0; block * blockSize < count; ++block) {
    const std::size_t first = block * blockSize;
    const std::size_t k = std::min(blockSize, count - first);
    const std::size_t m = parityCountFor(k, ratio);
    if (m == 0) continue;
    const std::size_t length = shardBytes(fragments[0].totalBytes, blockSize, block);
    std::vector<std::vector<std::uint8_t>> padded(k);
    std::vector<unsigned char*> in(k), coded(m);
    for (std::size_t i = 0; i < k; ++i) {
      const Fragment& f = fragments[first + i];
      padded[i].assign(length, 0);
      std::copy(f.data.begin(), f.data.end(), padded[i].begin());
      in[i] = padded[i].data();
    }
    const std::size_t start = out.size();
    for (std::size_t j = 0; j < m; ++j) {
      ParityShard s;
      s.fields.frameId = frameId;
      s.fields.count = static_cast<std::uint16_t>(count);
      s.fields.totalBytes = fragments[0].totalBytes;
      s.fields.frameCrc = fragments[0].frameCrc;
      s.fields.capture_ns = capture_ns;
      s.fields.blockSize = static_cast<std::uint8_t>(blockSize);
      s.fields.block = static_cast<std::uint16_t>(block);
      s.fields.index = static_cast<std::uint8_t>(j);
      s.fields.parityCount = static_cast<std::uint8_t>(m);
      s.bytes.assign(length, 0);
      out.push_back(std::move(s));
    }
    for (std::size_t j = 0; j < m; ++j) coded[j] = out[start + j].bytes.data();
    const std::vector<unsigned char> a = cauchy(k, m);
    const std::vector<unsigned char> rows(a.begin() + static_cast<std::ptrdiff_t>(k * k), a.end());
    multiply(rows, k, in, coded, length);
  }
  return out;
}

bool rebuildBlock(std::vector<std::vector<std::uint8_t>>& data,
                  const std::vector<std::vector<std::uint8_t>>& parity, std::size_t length) {
  const std::size_t k = data.size();
  const std::size_t m = parity.size();
  if (k == 0 || length == 0 || k + m > 255) return false;
  // The first k shards present, as rows of the code's matrix.
  std::vector<std::size_t> rows;
  std::vector<unsigned char*> in;
  std::vector<std::size_t> lost;
  for (std::size_t i = 0; i < k; ++i) {
    if (data[i].empty()) {
      lost.push_back(i);
    } else if (data[i].size() != length) {
      return false;
    } else {
      rows.push_back(i);
      in.push_back(data[i].data());
    }
  }
  if (lost.empty()) return true;
  for (std::size_t j = 0; j < m && rows.size() < k; ++j) {
    if (parity[j].empty()) continue;
    if (parity[j].size() != length) return false;
    rows.push_back(k + j);
    in.push_back(const_cast<unsigned char*>(parity[j].data()));
  }
  if (rows.size() < k) return false;
  const std::vector<unsigned char> a = cauchy(k, m);
  std::vector<unsigned char> chosen(k * k), inverse(k * k);
  for (std::size_t r = 0; r < k; ++r) {
    std::copy_n(a.begin() + static_cast<std::ptrdiff_t>(rows[r] * k), k,
                chosen.begin() + static_cast<std::ptrdiff_t>(r * k));
  }
  if (gf_invert_matrix(chosen.data(), inverse.data(), static_cast<int>(k)) != 0) return false;
  // data = inverse . present: the lost shards are the inverse's rows of their indices.
  std::vector<unsigned char> decode(lost.size() * k);
  std::vector<unsigned char*> out(lost.size());
  for (std::size_t e = 0; e < lost.size(); ++e) {
    std::copy_n(inverse.begin() + static_cast<std::ptrdiff_t>(lost[e] * k), k,
                decode.begin() + static_cast<std::ptrdiff_t>(e * k));
    data[lost[e]].assign(length, 0);
    out[e] = data[lost[e]].data();
  }
  multiply(decode, k, in, out, length);
  return true;
}

}  // namespace microsnap::net
