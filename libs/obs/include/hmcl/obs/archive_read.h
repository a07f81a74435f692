// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace hmcl::obs
{
/** The longest sensor label or class name an archive may hold (far beyond any real one). */
constexpr std::size_t kMaxLabel = 4096;

/** Reads a string as MRPT writes one (`out << s`: a u32 length, then the bytes), refusing a
 *  length above `maxLength` with "<what>: corrupt length N" before allocating: MRPT's own
 *  `in >> s` sizes the string from the file's length, up to 4 GB. */
inline std::string readString(mrpt::serialization::CArchive& in, std::size_t maxLength,
                              const std::string& what)
{
  const auto n = in.ReadAs<uint32_t>();
  if (n > maxLength)
    throw std::runtime_error(what + ": corrupt length " + std::to_string(n) + " (at most " +
                             std::to_string(maxLength) + ")");
  std::string s(n, '\0');
  if (n) in.ReadBuffer(s.data(), n);
  return s;
}
/** Appends `n` values read with ReadBufferFixEndianness to `v`, growing it as the archive
 *  holds them (64 K values at a time): a corrupt count ends at the end of the data, not in one
 *  huge allocation. */
template <class T>
void readGrowing(mrpt::serialization::CArchive& in, std::vector<T>& v, std::size_t n)
{
  constexpr std::size_t kChunk = std::size_t(1) << 16;
  for (std::size_t done = 0; done < n;)
  {
    const std::size_t k = std::min(kChunk, n - done), at = v.size();
    v.resize(at + k);
    in.ReadBufferFixEndianness(v.data() + at, k);
    done += k;
  }
}
}  // namespace hmcl::obs
