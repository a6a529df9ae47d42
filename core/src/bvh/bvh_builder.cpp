// SPDX-License-Identifier: LGPL-3.0-or-later
// Every builder makes a canonical index tree first (children allocated after
// their parent) and then flattens it pre-order into escape-index arrays, as
// pbrt-v4 does; only the split policy differs between the modes.
#include "bvh/bvh_builder.h"

#include <rendergirl/error.h>

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <utility>

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#endif

namespace rg::bvh {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Leaf payloads keep the first triangle in 28 bits; staying below 2^27 also
// keeps the payload positive, so it can never read as RG_INNER_NODE.
constexpr uint64_t kMaxMeshTriangles = (1ull << 27) - 1;

// Four floats, coordinates in lanes 0..2. Binning spends its time on box
// min/max, which compilers leave scalar (and branchy) when written per component.
#if defined(__SSE2__) || defined(_M_X64)
struct F4 {
  __m128 v;
};
inline F4 Load(const float* p) {
  return {_mm_loadu_ps(p)};
}
inline F4 LoadAligned(const float* p) {
  return {_mm_load_ps(p)};
}
inline F4 Set(float x) {
  return {_mm_set1_ps(x)};
}
inline F4 Set(float x, float y, float z) {
  return {_mm_setr_ps(x, y, z, 0.0f)};
}
inline F4 Min(F4 a, F4 b) {
  return {_mm_min_ps(a.v, b.v)};
}
inline F4 Max(F4 a, F4 b) {
  return {_mm_max_ps(a.v, b.v)};
}
inline F4 operator+(F4 a, F4 b) {
  return {_mm_add_ps(a.v, b.v)};
}
inline F4 operator-(F4 a, F4 b) {
  return {_mm_sub_ps(a.v, b.v)};
}
inline F4 operator*(F4 a, F4 b) {
  return {_mm_mul_ps(a.v, b.v)};
}
inline void Store(float* out, F4 a) {
  _mm_storeu_ps(out, a.v);
}
// ex * ey + ey * ez + ez * ex of lanes 0..2.
inline float HalfAreaOf(F4 e) {
  const __m128 p = _mm_mul_ps(e.v, _mm_shuffle_ps(e.v, e.v, _MM_SHUFFLE(3, 0, 2, 1)));
  const __m128 yz = _mm_shuffle_ps(p, p, _MM_SHUFFLE(3, 3, 3, 1));
  return _mm_cvtss_f32(_mm_add_ss(_mm_add_ss(p, yz), _mm_movehl_ps(p, p)));
}
// Truncates lanes 0..2, each in [0, 255], into bytes 0..2 of one integer
// (byte 3 from lane 3), without a round trip through memory.
inline uint32_t ToBytes(F4 a) {
  const __m128i i = _mm_cvttps_epi32(a.v);
  const __m128i w = _mm_packs_epi32(i, i);
  return static_cast<uint32_t>(_mm_cvtsi128_si32(_mm_packus_epi16(w, w)));
}
#else
struct F4 {
  float v[4];
};
inline F4 Load(const float* p) {
  return {{p[0], p[1], p[2], p[3]}};
}
inline F4 LoadAligned(const float* p) {
  return Load(p);
}
inline F4 Set(float x) {
  return {{x, x, x, x}};
}
inline F4 Set(float x, float y, float z) {
  return {{x, y, z, 0.0f}};
}
template <typename Op>
inline F4 Lanes(F4 a, F4 b, Op op) {
  return {{op(a.v[0], b.v[0]), op(a.v[1], b.v[1]), op(a.v[2], b.v[2]), op(a.v[3], b.v[3])}};
}
inline F4 Min(F4 a, F4 b) {
  return Lanes(a, b, [](float x, float y) { return y < x ? y : x; });
}
inline F4 Max(F4 a, F4 b) {
  return Lanes(a, b, [](float x, float y) { return x < y ? y : x; });
}
inline F4 operator+(F4 a, F4 b) {
  return Lanes(a, b, [](float x, float y) { return x + y; });
}
inline F4 operator-(F4 a, F4 b) {
  return Lanes(a, b, [](float x, float y) { return x - y; });
}
inline F4 operator*(F4 a, F4 b) {
  return Lanes(a, b, [](float x, float y) { return x * y; });
}
inline void Store(float* out, F4 a) {
  std::copy(a.v, a.v + 4, out);
}
inline float HalfAreaOf(F4 e) {
  return e.v[0] * e.v[1] + e.v[1] * e.v[2] + e.v[2] * e.v[0];
}
inline uint32_t ToBytes(F4 a) {
  uint32_t r = 0;
  for (int k = 0; k < 4; ++k) r |= static_cast<uint32_t>(static_cast<int>(a.v[k])) << (8 * k);
  return r;
}
#endif

struct Aabb {
  F4 lo = Set(kInf);
  F4 hi = Set(-kInf);

  void Extend(F4 pLo, F4 pHi) {
    lo = Min(lo, pLo);
    hi = Max(hi, pHi);
  }
  void Extend(F4 p) { Extend(p, p); }
  void Extend(const Aabb& b) { Extend(b.lo, b.hi); }
};

// What a builder sorts: the box of a triangle or instance and the index of the
// primitive in the caller's span, as two aligned 4-float loads. Lane 3 of
// each holds the low 24 and the high 8 bits of the index as whole floats:
// integer bits there would read as denormals, and arithmetic on those (it
// happens on every lane) is many times slower.
struct alignas(16) PrimRef {
  float lo[4];
  float hi[4];

  F4 Lo() const { return LoadAligned(lo); }
  F4 Hi() const { return LoadAligned(hi); }
  // Twice the centroid: the builders only compare and bin centroids, and
  // lo + hi is one operation (it overflows only past 1.7e38, where binning
  // degrades to median splits). It is the same expression everywhere, so the
  // minimum over a range is exactly the minimum of its members.
  F4 Centroid2() const { return Lo() + Hi(); }
  uint32_t Index() const { return static_cast<uint32_t>(lo[3]) | static_cast<uint32_t>(hi[3]) << 24; }
};
static_assert(sizeof(PrimRef) == 32);

PrimRef MakePrim(const float* lo, const float* hi, uint32_t index) {
  return PrimRef{{lo[0], lo[1], lo[2], static_cast<float>(index & 0xFFFFFFu)},
                 {hi[0], hi[1], hi[2], static_cast<float>(index >> 24)}};
}

float CentroidOn(const PrimRef& p, int axis) {
  return p.lo[axis] + p.hi[axis];
}

// A node of the canonical tree; count == 0 marks an inner node.
struct BuildNode {
  float lo[3], hi[3];
  uint32_t left = 0, right = 0;
  uint32_t first = 0, count = 0;
};

enum class Policy { Sah, Median, Paper };

struct TreeOptions {
  Policy policy = Policy::Sah;
  uint32_t maxLeaf = 1;         // SAH stops here when splitting is not cheaper; median always splits above
  uint32_t coincidentLeaf = 1;  // largest leaf allowed when every centroid is the same point
};

struct Tree {
  std::vector<BuildNode> nodes;
  uint64_t leaves = 0;
  uint32_t maxDepth = 0;

  void AddLeaf(uint32_t node, uint32_t first, uint32_t count, uint32_t depth) {
    nodes[node].first = first;
    nodes[node].count = count;
    ++leaves;
    maxDepth = std::max(maxDepth, depth);
  }
  // Appends the two children of `parent`; returns the left one's index (the right follows).
  uint32_t AddChildren(uint32_t parent) {
    const auto left = static_cast<uint32_t>(nodes.size());
    nodes.emplace_back();
    nodes.emplace_back();
    nodes[parent].left = left;
    nodes[parent].right = left + 1;
    return left;
  }
};

void SetBox(BuildNode& node, const Aabb& box) {
  float lo[4], hi[4];
  Store(lo, box.lo);
  Store(hi, box.hi);
  std::copy(lo, lo + 3, node.lo);
  std::copy(hi, hi + 3, node.hi);
}

// A task's centroid bounds, the axis along which they spread widest, and
// whether every centroid is the same point.
struct CentroidSpread {
  float lo[4], hi[4];
  int widest = 0;
  bool coincident = false;

  explicit CentroidSpread(const Aabb& centroids) {
    Store(lo, centroids.lo);
    Store(hi, centroids.hi);
    for (int a = 1; a < 3; ++a)
      if (hi[a] - lo[a] > hi[widest] - lo[widest]) widest = a;
    coincident = !(hi[widest] - lo[widest] > 0.0f);
  }
};

// Maps (doubled) centroids to bins on all three axes at once. The partition
// reuses the bins computed here, so bin counts and the split always agree.
struct Binner {
  F4 base, scale;
  bool usable[3];

  // An axis can be binned when the centroids spread along it and the bin
  // scale kSahBins / extent is finite.
  static bool Usable(float extent) {
    return extent > 0.0f && std::isfinite(static_cast<float>(kSahBins) / extent);
  }

  explicit Binner(const Aabb& centroids) {
    float lo[4], hi[4], k[4] = {0, 0, 0, 0};
    Store(lo, centroids.lo);
    Store(hi, centroids.hi);
    for (int a = 0; a < 3; ++a) {
      const float extent = hi[a] - lo[a];
      usable[a] = Usable(extent);
      k[a] = usable[a] ? static_cast<float>(kSahBins) / extent : 0.0f;
    }
    base = Set(lo[0], lo[1], lo[2]);
    scale = Load(k);
  }
  bool Any() const { return usable[0] || usable[1] || usable[2]; }
  // Bin on axis a in byte a. No clamp at 0: base is the minimum of the very
  // same sums, so the difference is never negative.
  uint32_t Bins(const PrimRef& p) const {
    return ToBytes(Min((p.Centroid2() - base) * scale, Set(static_cast<float>(kSahBins - 1))));
  }
};

struct SahSplit {
  int axis = 0;
  int bin = 0;  // plane between bins bin - 1 and bin
  double cost = 0.0;
  uint32_t leftCount = 0;
  Aabb leftBox, rightBox;  // exact: unions of the bins on each side
};

// Per-build buffers, so that no node allocates.
struct Scratch {
  std::vector<uint32_t> bins;  // bin on axes 0, 1, 2 in bytes 0, 1, 2, by position in prims
  std::vector<PrimRef> prims;  // partition target
};

struct BinSet {
  std::array<std::array<Aabb, kSahBins>, 3> box;
  std::array<std::array<uint32_t, kSahBins>, 3> count{};
};

// Nodes at least this large spread their histogram over several bin sets.
constexpr uint32_t kWideNode = 64;
// Nodes up to this size skip the histogram (see FindSahSplitSmall).
constexpr uint32_t kSmallNode = 8;

// Bins prims[begin, end) on all three axes and leaves each primitive's bins in
// scratch.bins. Consecutive primitives are usually neighbours and fall in the
// same bin, so each update would wait for the previous one's store; rotating
// through kSets copies of the bins lets kSets updates overlap.
template <size_t kSets>
void Histogram(std::span<const PrimRef> prims, uint32_t begin, uint32_t end, const Binner& binner, Scratch& scratch,
               BinSet& merged) {
  std::array<BinSet, kSets - 1> extra;
  BinSet* sets[kSets];
  sets[0] = &merged;
  for (size_t k = 1; k < kSets; ++k) sets[k] = &extra[k - 1];
  uint32_t* ids = scratch.bins.data();
  size_t k = 0;
  for (uint32_t i = begin; i < end; ++i) {
    BinSet& bins = *sets[k];
    k = k + 1 == kSets ? 0 : k + 1;
    const F4 lo = prims[i].Lo(), hi = prims[i].Hi();
    const uint32_t id = binner.Bins(prims[i]);
    ids[i] = id;
    const uint32_t x = id & 0xFFu, y = (id >> 8) & 0xFFu, z = (id >> 16) & 0xFFu;
    // Written out per axis: a loop over axes made GCC spill the bin indices
    // to the stack and reload them.
    bins.box[0][x].Extend(lo, hi);
    ++bins.count[0][x];
    bins.box[1][y].Extend(lo, hi);
    ++bins.count[1][y];
    bins.box[2][z].Extend(lo, hi);
    ++bins.count[2][z];
  }
  for (const BinSet& other : extra)
    for (int a = 0; a < 3; ++a)
      for (int s = 0; s < kSahBins; ++s) {
        merged.box[a][s].Extend(other.box[a][s]);
        merged.count[a][s] += other.count[a][s];
      }
}

// Areas in units of the node's largest extent: the products stay within
// [0, 3], so float does not overflow whatever the scene's units.
struct AreaScale {
  F4 scale;
  float nodeArea;

  explicit AreaScale(const Aabb& box) {
    float lo[4], hi[4];
    Store(lo, box.lo);
    Store(hi, box.hi);
    const float maxExtent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    float norm = maxExtent > 0.0f ? 1.0f / maxExtent : 1.0f;
    if (!std::isfinite(norm)) norm = 1.0f;
    scale = Set(norm);
    nodeArea = (*this)(box);
  }
  float operator()(const Aabb& b) const { return HalfAreaOf((b.hi - b.lo) * scale); }
  double Cost(float raw) const {
    return kTraversalCost + kIntersectionCost * double(raw) / (nodeArea > 0.0f ? double(nodeArea) : 1.0);
  }
};

// Best binned-SAH plane of prims[begin, end); false when no plane has
// primitives on both sides. Leaves each primitive's bins in scratch.bins.
bool FindSahSplit(std::span<const PrimRef> prims, uint32_t begin, uint32_t end, const Aabb& box, const Binner& binner,
                  Scratch& scratch, SahSplit& best) {
  BinSet bins;
  if (end - begin >= kWideNode)
    Histogram<4>(prims, begin, end, binner, scratch, bins);
  else
    Histogram<1>(prims, begin, end, binner, scratch, bins);

  const AreaScale area(box);
  float bestRaw = kInf;
  for (int a = 0; a < 3; ++a) {
    if (!binner.usable[a]) continue;
    // Only planes between non-empty bins differ; sweeping just those saves
    // work on the many smaller nodes.
    int order[kSahBins];
    int m = 0;
    for (int s = 0; s < kSahBins; ++s) {
      order[m] = s;
      m += bins.count[a][s] != 0 ? 1 : 0;
    }
    float rightCost[kSahBins];
    F4 rightLo[kSahBins], rightHi[kSahBins];
    Aabb acc;
    uint32_t n = 0;
    for (int k = m - 1; k > 0; --k) {
      acc.Extend(bins.box[a][order[k]]);
      n += bins.count[a][order[k]];
      rightCost[k] = area(acc) * static_cast<float>(n);
      rightLo[k] = acc.lo;
      rightHi[k] = acc.hi;
    }
    acc = Aabb();
    n = 0;
    for (int k = 1; k < m; ++k) {
      acc.Extend(bins.box[a][order[k - 1]]);
      n += bins.count[a][order[k - 1]];
      const float cost = area(acc) * static_cast<float>(n) + rightCost[k];
      if (cost < bestRaw) {
        bestRaw = cost;
        best.axis = a;
        best.bin = order[k];
        best.leftCount = n;
        best.leftBox = acc;
        best.rightBox.lo = rightLo[k];
        best.rightBox.hi = rightHi[k];
      }
    }
  }
  if (!(bestRaw < kInf)) return false;
  best.cost = area.Cost(bestRaw);
  return true;
}

// FindSahSplit for nodes of at most kSmallNode primitives, which are most
// nodes: the same bins, planes, sums and tie-breaks (so the same split), but
// over the primitives sorted by bin instead of a 48-bin histogram whose
// setup and sweeps would cost more than the primitives themselves.
template <uint32_t n>
bool FindSahSplitSmallN(std::span<const PrimRef> prims, uint32_t begin, const Aabb& box, const Binner& binner,
                        Scratch& scratch, SahSplit& best) {
  int bins[3][n];
  F4 lo[n], hi[n];
  for (uint32_t k = 0; k < n; ++k) {
    const PrimRef& p = prims[begin + k];
    lo[k] = p.Lo();
    hi[k] = p.Hi();
    const uint32_t id = binner.Bins(p);
    scratch.bins[begin + k] = id;
    for (int a = 0; a < 3; ++a) bins[a][k] = static_cast<int>((id >> (8 * a)) & 0xFFu);
  }

  const AreaScale area(box);
  float bestRaw = kInf;
  if constexpr (n == 2) {
    // Half of these calls: every plane gives the same two one-primitive sides,
    // so the first axis that separates them wins, as in the sweep.
    for (int a = 0; a < 3; ++a) {
      if (!binner.usable[a] || bins[a][0] == bins[a][1]) continue;
      const uint32_t left = bins[a][0] < bins[a][1] ? 0 : 1;
      best.axis = a;
      best.bin = bins[a][1 - left];
      best.leftCount = 1;
      best.leftBox.lo = lo[left];
      best.leftBox.hi = hi[left];
      best.rightBox.lo = lo[1 - left];
      best.rightBox.hi = hi[1 - left];
      best.cost = area.Cost(area(best.leftBox) * 1.0f + area(best.rightBox) * 1.0f);
      return true;
    }
    return false;
  }
  for (int a = 0; a < 3; ++a) {
    if (!binner.usable[a]) continue;
    const int* bin = bins[a];
    // Stable order by bin through ranks: branch-free, where an insertion
    // sort's branches fail on every other comparison.
    uint32_t key[n], order[n];
    for (uint32_t k = 0; k < n; ++k) key[k] = static_cast<uint32_t>(bin[k]) * kSmallNode + k;
    for (uint32_t k = 0; k < n; ++k) {
      uint32_t rank = 0;
      for (uint32_t j = 0; j < n; ++j) rank += key[j] < key[k] ? 1u : 0u;
      order[rank] = k;
    }
    // Plane k lies between order[k - 1] and order[k], where their bins differ.
    float rightCost[n];
    F4 rightLo[n], rightHi[n];
    Aabb acc;
    for (uint32_t k = n - 1; k > 0; --k) {
      acc.Extend(lo[order[k]], hi[order[k]]);
      rightCost[k] = area(acc) * static_cast<float>(n - k);
      rightLo[k] = acc.lo;
      rightHi[k] = acc.hi;
    }
    acc = Aabb();
    for (uint32_t k = 1; k < n; ++k) {
      acc.Extend(lo[order[k - 1]], hi[order[k - 1]]);
      if (bin[order[k - 1]] == bin[order[k]]) continue;
      const float cost = area(acc) * static_cast<float>(k) + rightCost[k];
      if (cost < bestRaw) {
        bestRaw = cost;
        best.axis = a;
        best.bin = bin[order[k]];
        best.leftCount = k;
        best.leftBox = acc;
        best.rightBox.lo = rightLo[k];
        best.rightBox.hi = rightHi[k];
      }
    }
  }
  if (!(bestRaw < kInf)) return false;
  best.cost = area.Cost(bestRaw);
  return true;
}

// The primitive count as a constant, so that the loops above unroll.
template <uint32_t... k>
constexpr auto SmallSplitTable(std::integer_sequence<uint32_t, k...>) {
  using Fn = bool (*)(std::span<const PrimRef>, uint32_t, const Aabb&, const Binner&, Scratch&, SahSplit&);
  return std::array<Fn, sizeof...(k)>{&FindSahSplitSmallN<k + 2>...};
}
bool FindSahSplitSmall(std::span<const PrimRef> prims, uint32_t begin, uint32_t end, const Aabb& box,
                       const Binner& binner, Scratch& scratch, SahSplit& best) {
  static constexpr auto table = SmallSplitTable(std::make_integer_sequence<uint32_t, kSmallNode - 1>());
  const uint32_t n = end - begin;
  return n >= 2 && n <= kSmallNode && table[n - 2](prims, begin, box, binner, scratch, best);
}

// dst[k] = src[k] for k in [from, to), gathering the centroid bounds. Two
// accumulators: one min/max chain would wait on its own latency every step.
void CopyBack(const PrimRef* src, uint32_t from, uint32_t to, PrimRef* dst, Aabb& centroids) {
  Aabb a = centroids, b;
  uint32_t k = from;
  for (; k + 2 <= to; k += 2) {
    dst[k] = src[k];
    dst[k + 1] = src[k + 1];
    a.Extend(src[k].Centroid2());
    b.Extend(src[k + 1].Centroid2());
  }
  if (k < to) {
    dst[k] = src[k];
    a.Extend(src[k].Centroid2());
  }
  a.Extend(b);
  centroids = a;
}

// Stable partition by the bins FindSahSplit left in scratch, through the
// scratch copy: no data-dependent branches. Returns the children's centroid bounds.
void PartitionSah(std::span<PrimRef> prims, uint32_t begin, uint32_t end, const SahSplit& split, Scratch& scratch,
                  Aabb& leftCentroids, Aabb& rightCentroids) {
  const uint32_t* ids = scratch.bins.data();
  PrimRef* out = scratch.prims.data();
  const uint32_t shift = 8 * static_cast<uint32_t>(split.axis);
  const uint32_t bin = static_cast<uint32_t>(split.bin);
  uint32_t l = 0, r = split.leftCount;
  for (uint32_t i = begin; i < end; ++i) {
    // Arithmetic select: compilers turn a ?: here into a branch that fails half the time.
    const uint32_t goesLeft = ((ids[i] >> shift) & 0xFFu) < bin ? 1u : 0u;
    const uint32_t mask = 0u - goesLeft;
    out[(l & mask) | (r & ~mask)] = prims[i];
    l += goesLeft;
    r += 1u - goesLeft;
  }
  CopyBack(out, 0, split.leftCount, prims.data() + begin, leftCentroids);
  CopyBack(out, split.leftCount, end - begin, prims.data() + begin, rightCentroids);
}

// Bounds of prims[begin, end) and of their centroids.
void RangeBounds(std::span<const PrimRef> prims, uint32_t begin, uint32_t end, Aabb& box, Aabb& centroids) {
  box = Aabb();
  centroids = Aabb();
  for (uint32_t i = begin; i < end; ++i) {
    box.Extend(prims[i].Lo(), prims[i].Hi());
    centroids.Extend(prims[i].Centroid2());
  }
}

// Ties break on the primitive index so that builds are deterministic.
uint32_t MedianSplit(std::span<PrimRef> prims, uint32_t begin, uint32_t end, int axis) {
  const uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(prims.begin() + begin, prims.begin() + mid, prims.begin() + end,
                   [axis](const PrimRef& a, const PrimRef& b) {
                     const float ca = CentroidOn(a, axis), cb = CentroidOn(b, axis);
                     return ca < cb || (ca == cb && a.Index() < b.Index());
                   });
  return mid;
}

struct Task {
  uint32_t node, begin, end, depth;
  Aabb box, centroids;
};

Tree BuildTree(std::span<PrimRef> prims, const TreeOptions& options) {
  Tree tree;
  if (prims.empty()) return tree;
  tree.nodes.reserve(2 * prims.size() - 1);
  tree.nodes.emplace_back();
  Scratch scratch;
  if (options.policy == Policy::Sah) {
    scratch.bins.resize(prims.size());
    scratch.prims.resize(prims.size());
  }

  std::vector<Task> stack;
  Task root{0, 0, static_cast<uint32_t>(prims.size()), 0, {}, {}};
  RangeBounds(prims, root.begin, root.end, root.box, root.centroids);
  stack.push_back(root);
  while (!stack.empty()) {
    const Task task = stack.back();
    stack.pop_back();
    const uint32_t count = task.end - task.begin;
    SetBox(tree.nodes[task.node], task.box);

    const CentroidSpread spread(task.centroids);
    const float* cLo = spread.lo;
    const float* cHi = spread.hi;
    const int widest = spread.widest;
    const bool coincident = spread.coincident;

    Task left{0, task.begin, task.begin, task.depth + 1, {}, {}};
    Task right{0, task.end, task.end, task.depth + 1, {}, {}};
    uint32_t mid = task.begin;  // set by splits that leave children's bounds to RangeBounds
    bool bounded = false;       // true when the split already gave the children's bounds
    bool leaf = count <= 1;
    if (!leaf) {
      switch (options.policy) {
        case Policy::Paper:
          mid = MedianSplit(prims, task.begin, task.end, task.depth % 2 == 0 ? 0 : 1);
          break;
        case Policy::Median:
          if (count <= options.maxLeaf)
            leaf = true;
          else
            mid = MedianSplit(prims, task.begin, task.end, widest);
          break;
        case Policy::Sah: {
          if (count == 2 && task.depth < kMaxSahDepth && !coincident) {
            // A third of all nodes. Binning two centroids puts one in bin 0
            // and the other in the last on every axis where they differ, so
            // FindSahSplitSmall's answer is the first such axis (whose bin
            // scale is finite): the same split and cost, without the binner.
            int axis = -1;
            for (int a = 0; a < 3 && axis < 0; ++a)
              if (Binner::Usable(cHi[a] - cLo[a])) axis = a;
            if (axis >= 0) {
              PrimRef* p = prims.data() + task.begin;
              const bool swap = !(CentroidOn(p[0], axis) < CentroidOn(p[1], axis));
              const AreaScale area(task.box);
              Aabb a0, a1;
              a0.Extend(p[0].Lo(), p[0].Hi());
              a1.Extend(p[1].Lo(), p[1].Hi());
              const double cost = area.Cost(area(a0) + area(a1));  // either order: + commutes
              if (cost >= kIntersectionCost * count && count <= options.maxLeaf) {
                leaf = true;
              } else {
                if (swap) std::swap(p[0], p[1]);
                left.box.Extend(p[0].Lo(), p[0].Hi());
                right.box.Extend(p[1].Lo(), p[1].Hi());
                left.centroids.Extend(p[0].Centroid2());
                right.centroids.Extend(p[1].Centroid2());
                mid = task.begin + 1;
                bounded = true;
              }
              break;
            }
          }
          const Binner binner(task.centroids);
          SahSplit split;
          if (task.depth >= kMaxSahDepth) {
            // Below this depth splits halve the range, so no tree is deeper than
            // kMaxSahDepth + log2(count), which the ordered traversal's stack holds.
            if (count <= options.maxLeaf)
              leaf = true;
            else
              mid = coincident ? task.begin + count / 2 : MedianSplit(prims, task.begin, task.end, widest);
          } else if (coincident || !binner.Any()) {
            // Identical centroids gain nothing from splitting; only leaf size forces it.
            if (count <= (coincident ? options.coincidentLeaf : options.maxLeaf))
              leaf = true;
            else
              mid = coincident ? task.begin + count / 2 : MedianSplit(prims, task.begin, task.end, widest);
          } else if (!(count <= kSmallNode ? FindSahSplitSmall : FindSahSplit)(prims, task.begin, task.end, task.box,
                                                                               binner, scratch, split)) {
            if (count <= options.maxLeaf)
              leaf = true;
            else
              mid = MedianSplit(prims, task.begin, task.end, widest);
          } else if (split.cost >= kIntersectionCost * count && count <= options.maxLeaf) {
            leaf = true;
          } else {
            PartitionSah(prims, task.begin, task.end, split, scratch, left.centroids, right.centroids);
            left.box = split.leftBox;
            right.box = split.rightBox;
            mid = task.begin + split.leftCount;
            bounded = true;
          }
          break;
        }
      }
    }

    if (leaf) {
      tree.AddLeaf(task.node, task.begin, count, task.depth);
      continue;
    }
    left.end = right.begin = mid;
    if (!bounded) {
      RangeBounds(prims, left.begin, left.end, left.box, left.centroids);
      RangeBounds(prims, right.begin, right.end, right.box, right.centroids);
    }
    left.node = tree.AddChildren(task.node);
    right.node = left.node + 1;
    // Left on top of the stack: its primitives are the ones just touched.
    stack.push_back(right);
    stack.push_back(left);
  }
  return tree;
}

// ------------------------------------------------------------ spatial splits
// SBVH (Stich, Friedrich and Dietrich 2009): a node may also split at a plane
// that cuts triangles, each cut triangle referenced on both sides with the box
// of its part there. References live in one array with spare room: a task owns
// [begin, end) and may grow into [end, spare); a spatial split writes its
// duplicates there, and both children get a share of the room left. Leaves are
// compacted at the end. The clipped boxes are conservative (computed in double,
// widened and rounded outward), so every point of a triangle lies in the box of
// some leaf that references it, which is what the walks need for the same hits.

// Spatial bins per axis.
constexpr int kSpatialBins = 16;
// Spatial splits are tried only where the object split's children overlap by
// more than this fraction of the root's (or the scene's, if larger) half area:
// the paper's alpha. Its value and the bin count were chosen by build time
// against speed per ray (docs/PERFORMANCE_LOG.md): a smaller alpha or more
// bins cost build time and bought no speed.
constexpr float kSpatialOverlap = 1e-3f;

struct Geometry {
  std::span<const Vec3> vertices;
  std::span<const Triangle> triangles;
};

// One float step towards -inf / +inf from a finite float (the bit pattern
// moves by one; zero steps to the smallest denormal of the wanted sign).
float StepDown(float f) {
  if (f == 0.0f) return -std::numeric_limits<float>::denorm_min();
  const uint32_t b = std::bit_cast<uint32_t>(f);
  return std::bit_cast<float>(f > 0.0f ? b - 1u : b + 1u);
}
float StepUp(float f) {
  if (f == 0.0f) return std::numeric_limits<float>::denorm_min();
  const uint32_t b = std::bit_cast<uint32_t>(f);
  return std::bit_cast<float>(f > 0.0f ? b + 1u : b - 1u);
}
// The largest float at most x / the smallest at least x (x finite, within float range).
float RoundDown(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) > x ? StepDown(f) : f;
}
float RoundUp(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) < x ? StepUp(f) : f;
}

// The vertices of p's triangle in double; returns the widening that bounds
// computed from them get: far above the rounding of the few double operations
// on these magnitudes (and `plane`'s), far below a float ulp of them.
double TriangleVertices(const Geometry& g, const PrimRef& p, double plane, double (&v)[3][3]) {
  const Triangle& t = g.triangles[p.Index()];
  double scale = std::fabs(plane);
  for (int k = 0; k < 3; ++k) {
    const Vec3 q = g.vertices[t.v[k]];
    v[k][0] = q.x;
    v[k][1] = q.y;
    v[k][2] = q.z;
    scale = std::max({scale, std::fabs(v[k][0]), std::fabs(v[k][1]), std::fabs(v[k][2])});
  }
  return scale * 0x1p-36;
}

void Grow(double* lo, double* hi, const double* q) {
  for (int c = 0; c < 3; ++c) {
    lo[c] = std::min(lo[c], q[c]);
    hi[c] = std::max(hi[c], q[c]);
  }
}

// Where edge u-w crosses `plane` on `axis` strictly between its ends: grows
// every box given (lo, hi pairs) by that point.
template <typename... Boxes>
void GrowByCrossing(const double* u, const double* w, int axis, double plane, Boxes... boxes) {
  if (!((u[axis] < plane && w[axis] > plane) || (u[axis] > plane && w[axis] < plane))) return;
  const double f = (plane - u[axis]) / (w[axis] - u[axis]);
  double q[3];
  for (int c = 0; c < 3; ++c) q[c] = u[c] + f * (w[c] - u[c]);
  q[axis] = plane;
  (Grow(boxes.first, boxes.second, q), ...);
}

// out = p with the box [lo - eps, hi + eps] rounded outward to float, clamped
// to p's box and to [from, to] on `axis`; false when that is empty.
bool MakePart(const PrimRef& p, const double* lo, const double* hi, double eps, int axis, float from, float to,
              PrimRef& out) {
  if (!(lo[0] <= hi[0])) return false;
  out = p;
  for (int c = 0; c < 3; ++c) {
    out.lo[c] = std::max(RoundDown(lo[c] - eps), p.lo[c]);
    out.hi[c] = std::min(RoundUp(hi[c] + eps), p.hi[c]);
  }
  out.lo[axis] = std::max(out.lo[axis], from);
  out.hi[axis] = std::min(out.hi[axis], to);
  for (int c = 0; c < 3; ++c)
    if (!(out.lo[c] <= out.hi[c])) return false;
  return true;
}

// Cuts reference p at `plane` on `axis`: each side gets the bounds of the
// triangle's part there (its vertices on that side and the edges' crossings),
// clamped to p's box and to its side of the plane (MakePart). A side the
// triangle does not reach comes back empty.
void SplitRef(const Geometry& g, const PrimRef& p, int axis, float plane, PrimRef& left, bool& hasLeft,
              PrimRef& right, bool& hasRight) {
  double v[3][3];
  const double pl = plane;
  const double eps = TriangleVertices(g, p, pl, v);
  double lLo[3] = {kInf, kInf, kInf}, lHi[3] = {-kInf, -kInf, -kInf};
  double rLo[3] = {kInf, kInf, kInf}, rHi[3] = {-kInf, -kInf, -kInf};
  for (int e = 0; e < 3; ++e) {
    const double* a = v[e];
    if (a[axis] <= pl) Grow(lLo, lHi, a);
    if (a[axis] >= pl) Grow(rLo, rHi, a);
    GrowByCrossing(a, v[e == 2 ? 0 : e + 1], axis, pl, std::pair{lLo, lHi}, std::pair{rLo, rHi});
  }
  hasLeft = MakePart(p, lLo, lHi, eps, axis, -kInf, plane, left);
  hasRight = MakePart(p, rLo, rHi, eps, axis, plane, kInf, right);
}

// The part of reference p between planes s0 <= s1 on `axis` (its vertices in
// the slab and the edges' crossings of both planes, MakePart as in SplitRef);
// false when the triangle does not reach into it. Binning only: the split
// itself is made by SplitRef.
bool SlabPiece(const Geometry& g, const PrimRef& p, int axis, float s0, float s1, PrimRef& out) {
  double v[3][3];
  const double a0 = s0, a1 = s1;
  const double eps = TriangleVertices(g, p, std::max(std::fabs(a0), std::fabs(a1)), v);
  double lo[3] = {kInf, kInf, kInf}, hi[3] = {-kInf, -kInf, -kInf};
  for (int e = 0; e < 3; ++e) {
    const double* u = v[e];
    const double* w = v[e == 2 ? 0 : e + 1];
    if (u[axis] >= a0 && u[axis] <= a1) Grow(lo, hi, u);
    GrowByCrossing(u, w, axis, a0, std::pair{lo, hi});
    GrowByCrossing(u, w, axis, a1, std::pair{lo, hi});
  }
  return MakePart(p, lo, hi, eps, axis, s0, s1, out);
}

struct SpatialSplit {
  int axis = 0;
  float plane = 0.0f;
  double cost = 0.0;
};

// Best spatial plane of refs[begin, end) over kSpatialBins bins of the node's
// box per axis whose two sides hold at most `room` references together; false
// when none has references on both sides.
bool FindSpatialSplit(std::span<const PrimRef> refs, uint32_t begin, uint32_t end, const Aabb& box,
                      const Geometry& g, uint32_t room, SpatialSplit& best) {
  float lo[4], hi[4];
  Store(lo, box.lo);
  Store(hi, box.hi);
  const AreaScale area(box);
  float bestRaw = kInf;
  for (int a = 0; a < 3; ++a) {
    const float extent = hi[a] - lo[a];
    if (!(extent > 0.0f)) continue;
    const float step = extent / static_cast<float>(kSpatialBins);
    auto planeAt = [&](int k) { return k >= kSpatialBins ? hi[a] : lo[a] + step * static_cast<float>(k); };
    auto binOf = [&](float x) {
      const int b = static_cast<int>((x - lo[a]) / step);
      return std::clamp(b, 0, kSpatialBins - 1);
    };
    Aabb bins[kSpatialBins];
    uint32_t enter[kSpatialBins] = {}, exit[kSpatialBins] = {};
    for (uint32_t i = begin; i < end; ++i) {
      const PrimRef& p = refs[i];
      const int first = binOf(p.lo[a]), last = binOf(p.hi[a]);
      ++enter[first];
      ++exit[last];
      if (first == last) {
        bins[first].Extend(p.Lo(), p.Hi());
        continue;
      }
      for (int k = first; k <= last; ++k) {
        PrimRef piece;
        if (SlabPiece(g, p, a, std::max(planeAt(k), p.lo[a]), std::min(planeAt(k + 1), p.hi[a]), piece))
          bins[k].Extend(piece.Lo(), piece.Hi());
      }
    }
    float rightCost[kSpatialBins];
    uint32_t rightCount[kSpatialBins];
    Aabb acc;
    uint32_t n = 0;
    for (int k = kSpatialBins - 1; k > 0; --k) {
      acc.Extend(bins[k]);
      n += exit[k];
      rightCost[k] = area(acc) * static_cast<float>(n);
      rightCount[k] = n;
    }
    acc = Aabb();
    n = 0;
    for (int k = 1; k < kSpatialBins; ++k) {
      acc.Extend(bins[k - 1]);
      n += enter[k - 1];
      if (n == 0 || rightCount[k] == 0 || uint64_t(n) + rightCount[k] > room) continue;
      const float cost = area(acc) * static_cast<float>(n) + rightCost[k];
      if (cost < bestRaw) {
        bestRaw = cost;
        best.axis = a;
        best.plane = planeAt(k);
      }
    }
  }
  if (!(bestRaw < kInf)) return false;
  best.cost = area.Cost(bestRaw);
  return true;
}

// Half area of the intersection of two boxes (0 when they do not overlap).
float OverlapArea(const Aabb& a, const Aabb& b) {
  const F4 lo = Max(a.lo, b.lo), hi = Min(a.hi, b.hi);
  float l[4], h[4];
  Store(l, lo);
  Store(h, hi);
  for (int k = 0; k < 3; ++k)
    if (!(l[k] <= h[k])) return 0.0f;
  return HalfAreaOf(hi - lo);
}

float HalfAreaOfBox(const Aabb& b) {
  return HalfAreaOf(b.hi - b.lo);
}

struct SpatialTask {
  uint32_t node, begin, end, spare, depth;
  Aabb box, centroids;
};

// Splits refs[task.begin, task.end) at the spatial plane: left gets the
// references wholly at or below it, right those wholly at or above it, and a
// reference that straddles it is cut, one part each side. Both sides are
// written back with room to spare in proportion to their sizes, and left and
// right get their ranges, boxes and centroid bounds. False, with refs
// untouched, when the cut leaves a side empty or does not fit the task's room.
bool PartitionSpatial(std::vector<PrimRef>& refs, const SpatialTask& task, const SpatialSplit& spatial,
                      const Geometry& g, Scratch& scratch, SpatialTask& left, SpatialTask& right) {
  const int a = spatial.axis;
  const float plane = spatial.plane;
  uint32_t nl = 0, nr = 0;
  for (uint32_t i = task.begin; i < task.end; ++i) {
    const PrimRef& p = refs[i];
    if (p.hi[a] <= plane) ++nl;
    else if (p.lo[a] >= plane) ++nr;
    else { ++nl; ++nr; }
  }
  if (nl == 0 || nr == 0 || nl + nr > task.spare - task.begin) return false;
  PrimRef* out = scratch.prims.data();
  uint32_t l = 0, r = nl;
  for (uint32_t i = task.begin; i < task.end; ++i) {
    const PrimRef& p = refs[i];
    if (p.hi[a] <= plane) {
      out[l++] = p;
    } else if (p.lo[a] >= plane) {
      out[r++] = p;
    } else {
      PrimRef lp, rp;
      bool hasL, hasR;
      SplitRef(g, p, a, plane, lp, hasL, rp, hasR);
      if (!hasL && !hasR) {
        out[l++] = p;  // cannot happen with the widened bounds; keep the whole reference
        continue;
      }
      if (hasL) out[l++] = lp;
      if (hasR) out[r++] = rp;
    }
  }
  // A cut whose left part came out empty left a gap: close it.
  const uint32_t nL = l, nR = r - nl;
  if (l < nl) std::copy(out + nl, out + r, out + l);
  if (nL == 0 || nR == 0) return false;
  const uint32_t room = (task.spare - task.begin) - (nL + nR);
  const uint32_t roomL = static_cast<uint32_t>(uint64_t(room) * nL / (nL + nR));
  left.end = task.begin + nL;
  left.spare = left.end + roomL;
  right.begin = left.spare;
  right.end = right.begin + nR;
  left.box = left.centroids = Aabb();
  right.box = right.centroids = Aabb();
  for (uint32_t k = 0; k < nL; ++k) {
    refs[task.begin + k] = out[k];
    left.box.Extend(out[k].Lo(), out[k].Hi());
    left.centroids.Extend(out[k].Centroid2());
  }
  for (uint32_t k = 0; k < nR; ++k) {
    refs[right.begin + k] = out[nL + k];
    right.box.Extend(out[nL + k].Lo(), out[nL + k].Hi());
    right.centroids.Extend(out[nL + k].Centroid2());
  }
  return true;
}

// BuildTree's SAH policy with spatial splits over refs, which is resized to
// `capacity` references and, on return, holds the leaves' references packed.
// Spatial splits are tried where the object split's children overlap by more
// than kSpatialOverlap of max(the root's half area, sceneArea).
Tree BuildTreeSpatial(std::vector<PrimRef>& refs, uint32_t capacity, const TreeOptions& options, const Geometry& g,
                      float sceneArea) {
  Tree tree;
  if (refs.empty()) return tree;
  const uint32_t initial = static_cast<uint32_t>(refs.size());
  capacity = std::max(capacity, initial);
  refs.resize(capacity);
  tree.nodes.reserve(2 * static_cast<size_t>(capacity));
  tree.nodes.emplace_back();
  Scratch scratch;
  scratch.bins.resize(capacity);
  scratch.prims.resize(capacity);

  std::vector<SpatialTask> stack;
  SpatialTask root{0, 0, initial, capacity, 0, {}, {}};
  RangeBounds(refs, root.begin, root.end, root.box, root.centroids);
  const float rootArea = std::max(HalfAreaOfBox(root.box), sceneArea);
  stack.push_back(root);
  while (!stack.empty()) {
    const SpatialTask task = stack.back();
    stack.pop_back();
    const uint32_t count = task.end - task.begin;
    SetBox(tree.nodes[task.node], task.box);
    const CentroidSpread spread(task.centroids);
    const int widest = spread.widest;
    const bool coincident = spread.coincident;

    SpatialTask left{0, task.begin, task.begin, 0, task.depth + 1, {}, {}};
    SpatialTask right{0, task.end, task.end, task.spare, task.depth + 1, {}, {}};
    bool leaf = count <= 1;
    bool bounded = false;
    bool spatialDone = false;
    uint32_t mid = task.begin;
    if (!leaf) {
      const Binner binner(task.centroids);
      SahSplit split;
      bool haveObject = false;
      if (task.depth < kMaxSahDepth && !coincident && binner.Any())
        haveObject = (count <= kSmallNode ? FindSahSplitSmall : FindSahSplit)(refs, task.begin, task.end, task.box,
                                                                               binner, scratch, split);
      SpatialSplit spatial;
      bool useSpatial = false;
      if (task.depth < kMaxSahDepth && task.spare > task.end &&
          (!haveObject || OverlapArea(split.leftBox, split.rightBox) > kSpatialOverlap * rootArea) &&
          FindSpatialSplit(refs, task.begin, task.end, task.box, g, task.spare - task.begin, spatial))
        useSpatial = !haveObject || spatial.cost < split.cost;
      const double bestCost = useSpatial ? spatial.cost : split.cost;
      // A leaf of at most `largest` references, else the range halved (the
      // coincident or median split).
      const auto leafOrHalve = [&](uint32_t largest) {
        if (count <= largest)
          leaf = true;
        else
          mid = coincident ? task.begin + count / 2 : MedianSplit(refs, task.begin, task.end, widest);
      };
      const auto takeObjectSplit = [&] {
        PartitionSah(refs, task.begin, task.end, split, scratch, left.centroids, right.centroids);
        left.box = split.leftBox;
        right.box = split.rightBox;
        mid = task.begin + split.leftCount;
        bounded = true;
      };
      if (task.depth >= kMaxSahDepth || (!haveObject && !useSpatial)) {
        leafOrHalve(coincident ? options.coincidentLeaf : options.maxLeaf);
      } else if (bestCost >= kIntersectionCost * count && count <= options.maxLeaf) {
        leaf = true;
      } else {
        spatialDone = useSpatial && PartitionSpatial(refs, task, spatial, g, scratch, left, right);
        if (spatialDone)
          bounded = true;
        else if (!haveObject)  // no object split, and the spatial one found no room after all
          leafOrHalve(options.maxLeaf);
        else if (split.cost >= kIntersectionCost * count && count <= options.maxLeaf)
          leaf = true;  // the spatial split that looked cheaper did not happen; the object split is not cheaper
        else
          takeObjectSplit();
      }
    }

    if (leaf) {
      tree.AddLeaf(task.node, task.begin, count, task.depth);
      continue;
    }
    if (!spatialDone) {
      // An object split of [begin, end): the right part moves up to give the
      // left its share of the spare room.
      const uint32_t nL = mid - task.begin, nR = task.end - mid;
      const uint32_t room = task.spare - task.end;
      const uint32_t roomL = static_cast<uint32_t>(uint64_t(room) * nL / count);
      if (roomL > 0) std::copy_backward(refs.begin() + mid, refs.begin() + task.end, refs.begin() + task.end + roomL);
      left.end = mid;
      left.spare = mid + roomL;
      right.begin = left.spare;
      right.end = right.begin + nR;
      if (!bounded) {
        RangeBounds(refs, left.begin, left.end, left.box, left.centroids);
        RangeBounds(refs, right.begin, right.end, right.box, right.centroids);
      }
    }
    left.node = tree.AddChildren(task.node);
    right.node = left.node + 1;
    stack.push_back(right);
    stack.push_back(left);
  }
  // Pack the leaves' references in node order.
  std::vector<PrimRef> packed;
  packed.reserve(capacity);
  for (BuildNode& node : tree.nodes) {
    if (node.count == 0) continue;
    const uint32_t first = static_cast<uint32_t>(packed.size());
    packed.insert(packed.end(), refs.begin() + node.first, refs.begin() + node.first + node.count);
    node.first = first;
  }
  refs = std::move(packed);
  return tree;
}

// Pre-order flattening: a node, then its left subtree, then its right subtree;
// escape is the index right after the node's subtree.
template <typename LeafPayload>
std::vector<RgBvhNode> Flatten(const Tree& tree, LeafPayload leafPayload) {
  const size_t n = tree.nodes.size();
  std::vector<RgBvhNode> out(n);
  if (n == 0) return out;
  // Children come after their parent, so one backward pass sizes every subtree.
  std::vector<uint32_t> size(n, 1);
  for (size_t i = n; i-- > 0;) {
    const BuildNode& node = tree.nodes[i];
    if (node.count == 0) size[i] = 1 + size[node.left] + size[node.right];
  }
  std::vector<uint32_t> stack{0};
  uint32_t next = 0;
  while (!stack.empty()) {
    const uint32_t i = stack.back();
    stack.pop_back();
    const BuildNode& node = tree.nodes[i];
    const uint32_t at = next++;
    RgBvhNode& o = out[at];
    o.lo_x = node.lo[0];
    o.lo_y = node.lo[1];
    o.lo_z = node.lo[2];
    o.hi_x = node.hi[0];
    o.hi_y = node.hi[1];
    o.hi_z = node.hi[2];
    o.escape = static_cast<rg_int>(at + size[i]);
    if (node.count == 0) {
      o.payload = RG_INNER_NODE;
      stack.push_back(node.right);
      stack.push_back(node.left);
    } else {
      o.payload = leafPayload(node);
    }
  }
  return out;
}

struct Filtered {
  std::vector<PrimRef> prims;
  uint64_t degenerate = 0;
  uint64_t nonFinite = 0;
  uint64_t outOfRange = 0;
};

Filtered FilterTriangles(std::span<const Vec3> vertices, std::span<const Triangle> triangles) {
  Filtered f;
  f.prims.reserve(triangles.size());
  for (size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& t = triangles[i];
    for (uint32_t v : t.v)
      if (v >= vertices.size())
        throw Error(fmt::format("triangle {} of the mesh uses vertex {}, but there are only {} vertices", i, v,
                                vertices.size()));
    const Vec3 a = vertices[t.v[0]], b = vertices[t.v[1]], c = vertices[t.v[2]];
    if (!IsFinite(a) || !IsFinite(b) || !IsFinite(c)) {
      ++f.nonFinite;
      continue;
    }
    auto inRange = [](const Vec3& p) {
      return std::fabs(p.x) <= kMaxCoordinate && std::fabs(p.y) <= kMaxCoordinate && std::fabs(p.z) <= kMaxCoordinate;
    };
    if (!inRange(a) || !inRange(b) || !inRange(c)) {
      ++f.outOfRange;
      continue;
    }
    // Double keeps tiny but valid slivers: a float cross product underflows to zero for them.
    const double e1[3] = {double(b.x) - a.x, double(b.y) - a.y, double(b.z) - a.z};
    const double e2[3] = {double(c.x) - a.x, double(c.y) - a.y, double(c.z) - a.z};
    const double nx = e1[1] * e2[2] - e1[2] * e2[1];
    const double ny = e1[2] * e2[0] - e1[0] * e2[2];
    const double nz = e1[0] * e2[1] - e1[1] * e2[0];
    if (a == b || b == c || a == c || (nx == 0.0 && ny == 0.0 && nz == 0.0)) {
      ++f.degenerate;
      continue;
    }
    const float lo[3] = {std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::min({a.z, b.z, c.z})};
    const float hi[3] = {std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}), std::max({a.z, b.z, c.z})};
    f.prims.push_back(MakePrim(lo, hi, static_cast<uint32_t>(i)));
  }
  if (f.prims.size() > kMaxMeshTriangles)
    throw Error(
        fmt::format("a mesh has {} triangles; a bottom level holds at most {}", f.prims.size(), kMaxMeshTriangles));
  return f;
}

// Triangles in the order of `prims`, and their bounds.
void EmitTriangles(std::span<const Vec3> vertices, std::span<const Triangle> triangles, uint32_t firstTriangleId,
                   std::span<const PrimRef> prims, BottomLevel& level) {
  level.triangles.resize(prims.size());
  Aabb bounds;
  for (size_t i = 0; i < prims.size(); ++i) {
    const PrimRef& p = prims[i];
    const Triangle& t = triangles[p.Index()];
    const Vec3 a = vertices[t.v[0]], b = vertices[t.v[1]], c = vertices[t.v[2]];
    level.triangles[i] = RgTriangle{a.x, a.y, a.z, firstTriangleId + p.Index(), b.x, b.y, b.z, 0u, c.x, c.y, c.z, 0u};
    bounds.Extend(p.Lo(), p.Hi());
  }
  if (!prims.empty()) {
    float lo[4], hi[4];
    Store(lo, bounds.lo);
    Store(hi, bounds.hi);
    level.bounds.lo = {lo[0], lo[1], lo[2]};
    level.bounds.hi = {hi[0], hi[1], hi[2]};
  }
}

TopLevel BuildTopLevel(std::span<const Bounds> instanceBounds, Policy policy) {
  std::vector<PrimRef> prims;
  prims.reserve(instanceBounds.size());
  for (size_t i = 0; i < instanceBounds.size(); ++i) {
    const Bounds& b = instanceBounds[i];
    if (!b.Valid() || !IsFinite(b.lo) || !IsFinite(b.hi)) continue;
    const float lo[3] = {b.lo.x, b.lo.y, b.lo.z};
    const float hi[3] = {b.hi.x, b.hi.y, b.hi.z};
    prims.push_back(MakePrim(lo, hi, static_cast<uint32_t>(i)));
  }
  TreeOptions options;
  options.policy = policy;
  const Tree tree = BuildTree(prims, options);
  TopLevel top;
  top.nodes = Flatten(tree, [&](const BuildNode& n) { return static_cast<int32_t>(prims[n.first].Index()); });
  top.leaves = tree.leaves;
  top.maxDepth = tree.maxDepth;
  top.sahCost = SahCost(top.nodes, true);
  return top;
}

double HalfArea(const RgBvhNode& n) {
  if (!(n.lo_x <= n.hi_x && n.lo_y <= n.hi_y && n.lo_z <= n.hi_z)) return 0.0;
  const double ex = double(n.hi_x) - n.lo_x, ey = double(n.hi_y) - n.lo_y, ez = double(n.hi_z) - n.lo_z;
  return ex * ey + ey * ez + ez * ex;
}

}  // namespace

BottomLevel BuildBottomLevel(std::span<const Vec3> vertices, std::span<const Triangle> triangles,
                             uint32_t firstTriangleId, BlasSplit split, float spatialArea) {
  Filtered f = FilterTriangles(vertices, triangles);
  TreeOptions options;
  options.policy = split == BlasSplit::Median ? Policy::Median : Policy::Sah;
  options.maxLeaf = std::min<uint32_t>(kMaxLeafTriangles, RG_LEAF_MAX_TRIS);
  options.coincidentLeaf = RG_LEAF_MAX_TRIS;
  const uint64_t kept = f.prims.size();
  Tree tree;
  if (split == BlasSplit::SahSpatial) {
    const uint64_t capacity =
        std::min<uint64_t>(kMaxMeshTriangles, kept + static_cast<uint64_t>(double(kept) * kSpatialReferenceBudget));
    tree = BuildTreeSpatial(f.prims, static_cast<uint32_t>(capacity), options, Geometry{vertices, triangles},
                            spatialArea);
  } else {
    tree = BuildTree(f.prims, options);
  }

  BottomLevel level;
  level.keptTriangles = kept;
  level.skippedDegenerate = f.degenerate;
  level.skippedNonFinite = f.nonFinite;
  level.skippedOutOfRange = f.outOfRange;
  level.nodes = Flatten(tree, [](const BuildNode& n) { return EncodeLeaf(n.first, n.count); });
  level.leaves = tree.leaves;
  level.maxDepth = tree.maxDepth;
  level.sahCost = SahCost(level.nodes, false);
  EmitTriangles(vertices, triangles, firstTriangleId, f.prims, level);
  return level;
}

BottomLevel GatherTriangles(std::span<const Vec3> vertices, std::span<const Triangle> triangles,
                            uint32_t firstTriangleId) {
  Filtered f = FilterTriangles(vertices, triangles);
  BottomLevel level;
  level.keptTriangles = f.prims.size();
  level.skippedDegenerate = f.degenerate;
  level.skippedNonFinite = f.nonFinite;
  level.skippedOutOfRange = f.outOfRange;
  EmitTriangles(vertices, triangles, firstTriangleId, f.prims, level);
  return level;
}

TopLevel BuildTopLevelSah(std::span<const Bounds> instanceBounds) {
  return BuildTopLevel(instanceBounds, Policy::Sah);
}

TopLevel BuildTopLevelPaper(std::span<const Bounds> instanceBounds) {
  return BuildTopLevel(instanceBounds, Policy::Paper);
}

double SahCost(std::span<const RgBvhNode> nodes, bool topLevel) {
  if (nodes.empty()) return 0.0;
  const double rootArea = HalfArea(nodes[0]);
  double cost = 0.0;
  for (const RgBvhNode& n : nodes) {
    // A root without area (all primitives in one point) weighs every node fully.
    const double weight = rootArea > 0.0 ? HalfArea(n) / rootArea : 1.0;
    if (n.payload == RG_INNER_NODE)
      cost += weight * kTraversalCost;
    else
      cost += weight * kIntersectionCost * (topLevel ? 1.0 : static_cast<double>(LeafCount(n.payload)));
  }
  return cost;
}

std::vector<RgBvhPair> ToPairs(std::span<const RgBvhNode> nodes, bool topLevel) {
  std::vector<RgBvhPair> pairs;
  if (nodes.empty()) return pairs;
  // Pre-order: inner node i has its left child at i + 1 and its right child
  // where the left subtree escapes to. Inner nodes are numbered in order.
  std::vector<int32_t> pairIndex(nodes.size(), -1);
  int32_t innerCount = 0;
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].payload == RG_INNER_NODE) pairIndex[i] = innerCount++;
  auto link = [&](size_t child, int32_t& out, uint32_t& count) {
    const RgBvhNode& n = nodes[child];
    if (n.payload == RG_INNER_NODE) {
      out = pairIndex[child];
      count = 0;
    } else if (topLevel) {
      out = ~n.payload;
      count = 1;
    } else {
      out = ~static_cast<int32_t>(LeafFirst(n.payload));
      count = LeafCount(n.payload);
    }
  };
  auto setBox = [](const RgBvhNode& n, float* lo, float* hi) {
    lo[0] = n.lo_x; lo[1] = n.lo_y; lo[2] = n.lo_z;
    hi[0] = n.hi_x; hi[1] = n.hi_y; hi[2] = n.hi_z;
  };
  auto makePair = [&](size_t left, std::optional<size_t> right) {
    RgBvhPair p{};
    float lo[3], hi[3];
    setBox(nodes[left], lo, hi);
    p.l_lo_x = lo[0]; p.l_lo_y = lo[1]; p.l_lo_z = lo[2];
    p.l_hi_x = hi[0]; p.l_hi_y = hi[1]; p.l_hi_z = hi[2];
    link(left, p.left, p.left_count);
    if (right) {
      setBox(nodes[*right], lo, hi);
      p.r_lo_x = lo[0]; p.r_lo_y = lo[1]; p.r_lo_z = lo[2];
      p.r_hi_x = hi[0]; p.r_hi_y = hi[1]; p.r_hi_z = hi[2];
      link(*right, p.right, p.right_count);
    } else {
      // An empty box no ray enters, and a leaf of nothing.
      const float inf = std::numeric_limits<float>::infinity();
      p.r_lo_x = p.r_lo_y = p.r_lo_z = inf;
      p.r_hi_x = p.r_hi_y = p.r_hi_z = -inf;
      p.right = ~0;
      p.right_count = 0;
    }
    return p;
  };
  if (innerCount == 0) {
    pairs.push_back(makePair(0, std::nullopt));
    return pairs;
  }
  pairs.reserve(static_cast<size_t>(innerCount));
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].payload != RG_INNER_NODE) continue;
    const size_t left = i + 1;
    const size_t right = static_cast<size_t>(nodes[left].escape);
    pairs.push_back(makePair(left, right));
  }
  return pairs;
}

std::vector<RgBvhQuad> ToQuads(std::span<const RgBvhNode> nodes) {
  std::vector<RgBvhQuad> quads;
  if (nodes.empty()) return quads;
  const auto inner = [&](size_t i) { return nodes[i].payload == RG_INNER_NODE; };
  const auto area = [&](size_t i) {
    const RgBvhNode& n = nodes[i];
    const double dx = double(n.hi_x) - n.lo_x, dy = double(n.hi_y) - n.lo_y, dz = double(n.hi_z) - n.lo_z;
    return dx * dy + dy * dz + dz * dx;
  };
  // Builds the quad for binary node `root` (pre-order, children after it) and
  // returns its index. Recursion depth is the tree's, at most kMaxSahDepth + 27.
  const auto build = [&](auto&& self, size_t root) -> int32_t {
    const int32_t index = static_cast<int32_t>(quads.size());
    quads.emplace_back();
    std::array<size_t, RG_WIDE> children{};
    int count = 0;
    if (!inner(root)) {
      children[count++] = root;
    } else {
      children[count++] = root + 1;
      children[count++] = static_cast<size_t>(nodes[root + 1].escape);
      while (count < RG_WIDE) {
        int best = -1;
        for (int k = 0; k < count; ++k)
          if (inner(children[k]) && (best < 0 || area(children[k]) > area(children[best]))) best = k;
        if (best < 0) break;
        const size_t open = children[best];
        children[best] = open + 1;
        children[count++] = static_cast<size_t>(nodes[open + 1].escape);
      }
    }
    const float inf = std::numeric_limits<float>::infinity();
    for (int k = 0; k < RG_WIDE; ++k) {
      float lo[3] = {inf, inf, inf}, hi[3] = {-inf, -inf, -inf};
      int32_t link = ~0;
      uint32_t leafCount = 0;
      if (k < count) {
        const RgBvhNode& n = nodes[children[k]];
        lo[0] = n.lo_x; lo[1] = n.lo_y; lo[2] = n.lo_z;
        hi[0] = n.hi_x; hi[1] = n.hi_y; hi[2] = n.hi_z;
        if (inner(children[k])) {
          link = self(self, children[k]);
        } else {
          link = ~static_cast<int32_t>(LeafFirst(n.payload));
          leafCount = LeafCount(n.payload);
        }
      }
      RgBvhQuad& q = quads[static_cast<size_t>(index)];  // self() may have moved the vector
      q.lo_x[k] = lo[0]; q.lo_y[k] = lo[1]; q.lo_z[k] = lo[2];
      q.hi_x[k] = hi[0]; q.hi_y[k] = hi[1]; q.hi_z[k] = hi[2];
      q.child[k] = link;
      q.count[k] = leafCount;
    }
    return index;
  };
  build(build, 0);
  return quads;
}

}  // namespace rg::bvh
