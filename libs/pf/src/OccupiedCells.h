// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The occupied cells of a grid of `ncell` cells (keys 0 .. ncell-1), numbered 0 .. size()-1
// in key order: a bitmap with per-word ranks when it is at most 32 MiB, else the sorted
// distinct keys. Built from one key per item (kNone, or a negative double: the item occupies
// no cell) on `threads` threads; the result does not depend on the thread count.
#include <algorithm>
#include <cstdint>
#include <vector>

namespace hmcl::pf::detail
{
class OccupiedCells
{
 public:
  static constexpr uint64_t kNone = ~uint64_t(0);
  static constexpr uint32_t kAbsent = ~uint32_t(0);

  static uint64_t key(uint64_t k) { return k; }
  static uint64_t key(double k) { return k < 0 ? kNone : uint64_t(k); }

  template <typename Key>
  OccupiedCells(const Key* keys, std::size_t n, uint64_t ncell, int threads)
      : m_bitmap(ncell <= (uint64_t(1) << 28))
  {
    const long nl = long(n);
    if (m_bitmap)
    {
      m_bits.assign(std::size_t((ncell + 63) / 64), 0);
      uint64_t* const bits = m_bits.data();
#pragma omp parallel for schedule(static) num_threads(threads)
      for (long i = 0; i < nl; ++i)
      {
        const uint64_t k = key(keys[i]);
        if (k == kNone) continue;
        const uint64_t b = uint64_t(1) << (k & 63);
        if (!(bits[k >> 6] & b)) __atomic_fetch_or(&bits[k >> 6], b, __ATOMIC_RELAXED);
      }
      m_rank.resize(m_bits.size() + 1);
      uint32_t acc = 0;
      for (std::size_t w = 0; w < m_bits.size(); ++w)
        m_rank[w] = acc, acc += uint32_t(popcount(m_bits[w]));
      m_rank.back() = acc;
      m_size = acc;
    }
    else
    {
      for (std::size_t i = 0; i < n; ++i)
        if (key(keys[i]) != kNone) m_sorted.push_back(key(keys[i]));
      std::sort(m_sorted.begin(), m_sorted.end());
      m_sorted.erase(std::unique(m_sorted.begin(), m_sorted.end()), m_sorted.end());
      m_size = m_sorted.size();
    }
  }

  std::size_t size() const
  {
    return m_size;
  }

  /** The number of a cell, or kAbsent when no item occupies it (or key >= ncell). */
  uint32_t find(uint64_t key) const
  {
    if (m_bitmap)
    {
      const std::size_t w = std::size_t(key >> 6);
      if (w >= m_bits.size()) return kAbsent;
      const uint64_t b = uint64_t(1) << (key & 63);
      if (!(m_bits[w] & b)) return kAbsent;
      return m_rank[w] + uint32_t(popcount(m_bits[w] & (b - 1)));
    }
    const auto it = std::lower_bound(m_sorted.begin(), m_sorted.end(), key);
    return it != m_sorted.end() && *it == key ? uint32_t(it - m_sorted.begin()) : kAbsent;
  }

  /** The keys of the occupied cells, in order. */
  std::vector<uint64_t> keys() const
  {
    if (!m_bitmap) return m_sorted;
    std::vector<uint64_t> out;
    out.reserve(m_size);
    for (std::size_t w = 0; w < m_bits.size(); ++w)
      for (uint64_t v = m_bits[w]; v; v &= v - 1)
        out.push_back(uint64_t(w) * 64 + uint64_t(__builtin_ctzll(v)));
    return out;
  }

 private:
  static uint32_t popcount(uint64_t v)
  {
    // inline (the builtin is a library call without -mpopcnt)
    v = v - ((v >> 1) & 0x5555555555555555ull);
    v = (v & 0x3333333333333333ull) + ((v >> 2) & 0x3333333333333333ull);
    v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0full;
    return uint32_t((v * 0x0101010101010101ull) >> 56);
  }

  bool m_bitmap;
  std::vector<uint64_t> m_bits;
  std::vector<uint32_t> m_rank;
  std::vector<uint64_t> m_sorted;
  std::size_t m_size = 0;
};
}  // namespace hmcl::pf::detail
