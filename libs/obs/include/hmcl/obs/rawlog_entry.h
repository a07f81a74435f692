// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/io/CStream.h>
#include <mrpt/serialization/CSerializable.h>

#include <cstdint>
#include <string>

namespace hmcl::obs
{
/** A read-only stream over another that can look at bytes before reading them. */
class CPeekableStream : public mrpt::io::CStream
{
 public:
  explicit CPeekableStream(mrpt::io::CStream& in) : m_in(in) {}
  /** Up to `n` next bytes, left to be read (fewer at the end of the stream). */
  std::string peek(std::size_t n);
  size_t Read(void* buf, size_t n) override;
  size_t Write(const void*, size_t) override;
  uint64_t Seek(int64_t, CStream::TSeekOrigin) override;
  uint64_t getTotalBytesCount() const override { return m_in.getTotalBytesCount(); }
  /** Bytes read so far. */
  uint64_t getPosition() const override { return m_read; }

 private:
  mrpt::io::CStream& m_in;
  std::string m_ahead;  ///< peeked, not read yet
  uint64_t m_read = 0;
};

/** The next object of a rawlog (MRPT's archive format) into `out`; false at the end of the
 *  stream (no byte left). CActionCollection and CSensoryFrame are read here, each element
 *  required to be an action or an observation: MRPT's own readers turn an element of any
 *  other class into a null pointer, which the collection's reader dereferences (a crash) and
 *  the frame's keeps. Every other class is read by MRPT. Throws std::runtime_error on a
 *  malformed, truncated or null entry (MRPT's exceptions pass through). */
bool readRawlogEntry(CPeekableStream& in, mrpt::serialization::CSerializable::Ptr& out);
}  // namespace hmcl::obs
