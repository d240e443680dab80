#include "graph/match_index.h"

#include <algorithm>
#include <array>
#include <cstring>

#include "features/cpu_dispatch.h"

namespace microsnap::graph {

namespace {

constexpr std::size_t kBlock = static_cast<std::size_t>(kHead) * MatchIndex::kLanes;
// One dimension of a block's nodes (GCC's and Clang's vector extension: as
// wide as the instruction set the caller was compiled for allows).
using Lanes = float __attribute__((vector_size(MatchIndex::kLanes * sizeof(float))));

float* headOf(std::vector<float>& heads, std::size_t slot) {
  return heads.data() + (slot / MatchIndex::kLanes) * kBlock + slot % MatchIndex::kLanes;
}

}  // namespace

MatchIndex::MatchIndex(const ViewGraph& g, double cell_deg)
    : g_(g), bearings_(cell_deg), groups_(static_cast<std::size_t>(bearings_.cellCount())) {}

void MatchIndex::place(int id, const features::Bearing& b) {
  const int before = bearings_.cellOf(id);
  bearings_.place(id, b);
  const int after = bearings_.cellOf(id);
  if (before == after) return;
  if (before >= 0) removeHead(id, before);
  addHead(id, after);
}

void MatchIndex::remove(int id) {
  const int before = bearings_.cellOf(id);
  bearings_.remove(id);
  if (before >= 0) removeHead(id, before);
}

void MatchIndex::addHead(int id, int cell) {
  const Node n = g_.nodeFromId(id);
  const int laplacian = g_.laplacian(n);
  std::vector<Group>& groups = groups_[static_cast<std::size_t>(cell)];
  auto it = std::find_if(groups.begin(), groups.end(),
                         [&](const Group& group) { return group.laplacian == laplacian; });
  if (it == groups.end()) {
    groups.push_back({laplacian, {}, {}});
    it = groups.end() - 1;
  }
  Group& group = *it;
  const std::size_t slot = group.ids.size();
  group.ids.push_back(id);
  if (slot % kLanes == 0) group.heads.resize(group.heads.size() + kBlock, 0.0f);
  float* head = headOf(group.heads, slot);
  const Descriptor& x = g_.descriptor(n);
  for (int j = 0; j < kHead; ++j) head[j * kLanes] = x[j];
  if (slotInGroup_.size() <= static_cast<std::size_t>(id)) {
    slotInGroup_.resize(static_cast<std::size_t>(id) + 1, -1);
  }
  slotInGroup_[static_cast<std::size_t>(id)] = static_cast<int>(slot);
}

void MatchIndex::removeHead(int id, int cell) {
  const int laplacian = g_.laplacian(g_.nodeFromId(id));
  std::vector<Group>& groups = groups_[static_cast<std::size_t>(cell)];
  const auto it = std::find_if(groups.begin(), groups.end(),
                               [&](const Group& group) { return group.laplacian == laplacian; });
  Group& group = *it;
  // Swap-remove: the group's last node takes the slot.
  const auto slot = static_cast<std::size_t>(slotInGroup_[static_cast<std::size_t>(id)]);
  const std::size_t last = group.ids.size() - 1;
  if (slot != last) {
    const int moved = group.ids[last];
    group.ids[slot] = moved;
    float* to = headOf(group.heads, slot);
    const float* from = headOf(group.heads, last);
    for (int j = 0; j < kHead; ++j) to[j * kLanes] = from[j * kLanes];
    slotInGroup_[static_cast<std::size_t>(moved)] = static_cast<int>(slot);
  }
  group.ids.pop_back();
  if (last % kLanes == 0) group.heads.resize(group.heads.size() - kBlock);
  slotInGroup_[static_cast<std::size_t>(id)] = -1;
}

MICROSNAP_CPU_CLONES void MatchIndex::openCandidates(const Local& local,
                                                     std::span<const Query> queries, float bound,
                                                     std::vector<std::vector<Open>>& out) const {
  out.assign(queries.size(), {});
  // The queries by sign, their heads side by side.
  struct Sign {
    int laplacian;
    std::vector<std::size_t> queries;
    std::vector<float> heads;  // [query][kHead]
  };
  std::vector<Sign> signs;
  for (std::size_t k = 0; k < queries.size(); ++k) {
    auto it = std::find_if(signs.begin(), signs.end(),
                           [&](const Sign& s) { return s.laplacian == queries[k].laplacian; });
    if (it == signs.end()) {
      signs.push_back({queries[k].laplacian, {}, {}});
      it = signs.end() - 1;
    }
    it->queries.push_back(k);
    it->heads.insert(it->heads.end(), queries[k].descriptor->begin(),
                     queries[k].descriptor->begin() + kHead);
  }
  for (std::size_t rank = 0; rank < local.cells.size(); ++rank) {
    for (const Group& group : groups_[static_cast<std::size_t>(local.cells[rank])]) {
      const auto sign = std::find_if(signs.begin(), signs.end(),
                                     [&](const Sign& s) { return s.laplacian == group.laplacian; });
      if (sign == signs.end()) continue;
      const std::size_t count = group.ids.size();
      for (std::size_t first = 0; first < count; first += kLanes) {
        // Each block is read once for all the frame's features of its sign.
        const float* block = group.heads.data() + (first / kLanes) * kBlock;
        const unsigned lanes = count - first >= kLanes ? 0xffu : (1u << (count - first)) - 1u;
        for (std::size_t k = 0; k < sign->queries.size(); ++k) {
          const float* q = sign->heads.data() + k * kHead;
          Lanes head{};
          auto open = [&] {
            const auto ruledOut = head * kLowerBoundScale >= bound;  // -1 where true
            unsigned o = 0;
            for (int l = 0; l < kLanes; ++l) o |= static_cast<unsigned>(ruledOut[l] == 0) << l;
            return o & lanes;
          };
          // Half the head first: most blocks are ruled out by it.
          for (int j = 0; j < kHead / 2; ++j) {
            Lanes x;
            std::memcpy(&x, block + static_cast<std::size_t>(j) * kLanes, sizeof x);
            const Lanes d = q[j] - x;  // q[j] in every lane
            head += d * d;
          }
          if (open() == 0) continue;
          for (int j = kHead / 2; j < kHead; ++j) {
            Lanes x;
            std::memcpy(&x, block + static_cast<std::size_t>(j) * kLanes, sizeof x);
            const Lanes d = q[j] - x;  // q[j] in every lane
            head += d * d;
          }
          for (unsigned o = open(), l = 0; o != 0; ++l, o >>= 1) {
            if ((o & 1u) == 0) continue;
            const int id = group.ids[first + l];
            if (id >= local.idLimit) continue;  // added while the frame is matched
            const Node n = g_.nodeFromId(id);
            if (g_.merged(n) || !g_.active(n) ||
                !bearingWithin_deg(g_.bearing(n), local.axis, local.radius_deg)) {
              continue;
            }
            out[sign->queries[k]].push_back(
                {id, head[l] * kLowerBoundScale,
                 static_cast<std::int64_t>(rank) << 32 | bearings_.slotOf(id)});
          }
        }
      }
    }
  }
}

void considerOpen(const ViewGraph& g, const Descriptor& q, std::span<const MatchIndex::Open> open,
                  const std::vector<char>& claimed, float bound, ClosestCandidates& c) {
  for (const MatchIndex::Open& o : open) {
    if (claimed[static_cast<std::size_t>(o.id)] || ruledOut(o.lowerBound, bound, c)) continue;
    const float d2 = distanceSquared(q, g.descriptor(g.nodeFromId(o.id)));
    if (d2 >= bound) continue;
    c.considerKeyed(d2, o.key, o.id);
  }
}

}  // namespace microsnap::graph
