// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/obs/rawlog_entry.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/rtti/CObject.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace hmcl::obs
{
std::string CPeekableStream::peek(std::size_t n)
{
  while (m_ahead.size() < n)
  {
    char buf[256];
    const std::size_t k = m_in.Read(buf, std::min(sizeof buf, n - m_ahead.size()));
    if (k == 0) break;
    m_ahead.append(buf, k);
  }
  return m_ahead.substr(0, n);
}

size_t CPeekableStream::Read(void* buf, size_t n)
{
  const std::size_t fromAhead = std::min(n, m_ahead.size());
  std::memcpy(buf, m_ahead.data(), fromAhead);
  m_ahead.erase(0, fromAhead);
  std::size_t done = fromAhead;
  while (done < n)
  {
    const std::size_t k = m_in.Read(static_cast<char*>(buf) + done, n - done);
    if (k == 0) break;
    done += k;
  }
  m_read += done;
  return done;
}

size_t CPeekableStream::Write(const void*, size_t)
{
  throw std::logic_error("CPeekableStream is read-only");
}

uint64_t CPeekableStream::Seek(int64_t, CStream::TSeekOrigin)
{
  throw std::logic_error("CPeekableStream cannot seek");
}

namespace
{
// MRPT's archive format (CArchive::WriteObject): a byte 0x80 | name length, the class name, a
// version byte, the object's fields, the end flag 0x88. Older files (bit 7 clear) are MRPT's.
constexpr uint8_t kEndFlag = 0x88;
constexpr uint32_t kMaxElements = 1u << 16;  ///< actions or observations in one entry

/** The class name of the next object, or "" if its header is not of the current format. */
std::string nextClass(CPeekableStream& in)
{
  const std::string b = in.peek(1);
  if (b.empty() || !(uint8_t(b[0]) & 0x80)) return {};
  const std::size_t len = uint8_t(b[0]) & 0x7f;
  const std::string h = in.peek(1 + len);
  return h.size() == 1 + len ? h.substr(1) : std::string();
}

/** Reads the header of the object nextClass() named; returns its version. */
uint8_t readHeader(mrpt::serialization::CArchive& a, const std::string& name)
{
  const auto len = a.ReadAs<uint8_t>();
  std::string n(len & 0x7f, '\0');
  a.ReadBuffer(n.data(), n.size());
  if (n != name) throw std::logic_error("readHeader: not the peeked class");
  return a.ReadAs<uint8_t>();
}

void readEndFlag(mrpt::serialization::CArchive& a, const std::string& what)
{
  if (a.ReadAs<uint8_t>() != kEndFlag) throw std::runtime_error(what + ": corrupt (no end flag)");
}

/** An element of a collection: a non-null object of class T. */
template <class T>
typename T::Ptr readElement(mrpt::serialization::CArchive& a, const std::string& what, uint32_t i)
{
  const auto obj = a.ReadObject();
  auto t = std::dynamic_pointer_cast<T>(obj);
  if (!t)
    throw std::runtime_error(
        what + ": element " + std::to_string(i) + " is " +
        (obj ? std::string("a ") + obj->GetRuntimeClass()->className
             : std::string("a null object")) +
        ", not a" + (std::is_same_v<T, mrpt::obs::CAction> ? "n action" : "n observation"));
  return t;
}

uint32_t readCount(mrpt::serialization::CArchive& a, const std::string& what)
{
  const auto n = a.ReadAs<uint32_t>();
  if (n > kMaxElements)
    throw std::runtime_error(what + ": corrupt element count " + std::to_string(n));
  return n;
}
}  // namespace

bool readRawlogEntry(CPeekableStream& in, mrpt::serialization::CSerializable::Ptr& out)
{
  out.reset();
  if (in.peek(1).empty()) return false;
  auto a = mrpt::serialization::archiveFrom(in);
  const std::string cls = nextClass(in);
  // the class MRPT will take the name for (it also finds a class by its last component:
  // a damaged namespace still names it)
  const mrpt::rtti::TRuntimeClassId* id =
      cls.empty() ? nullptr : mrpt::rtti::findRegisteredClass(cls);
  if (id == CLASS_ID(mrpt::obs::CActionCollection))
  {
    const std::string what = "CActionCollection";
    const uint8_t v = readHeader(a, cls);
    if (v != 0) throw std::runtime_error(what + ": unknown version " + std::to_string(v));
    auto c = mrpt::obs::CActionCollection::Create();
    const uint32_t n = readCount(a, what);
    for (uint32_t i = 0; i < n; ++i) c->insert(*readElement<mrpt::obs::CAction>(a, what, i));
    readEndFlag(a, what);
    out = c;
    return true;
  }
  if (id == CLASS_ID(mrpt::obs::CSensoryFrame))
  {
    const std::string what = "CSensoryFrame";
    const uint8_t v = readHeader(a, cls);
    if (v > 2) throw std::runtime_error(what + ": unknown version " + std::to_string(v));
    if (v < 2) a.ReadAs<uint32_t>();  // an ID, dropped in version 2
    mrpt::system::TTimeStamp stamp = INVALID_TIMESTAMP;
    if (v == 0) a.ReadBufferFixEndianness(&stamp, 1);
    auto f = mrpt::obs::CSensoryFrame::Create();
    const uint32_t n = readCount(a, what);
    for (uint32_t i = 0; i < n; ++i)
    {
      auto o = readElement<mrpt::obs::CObservation>(a, what, i);
      if (v == 0) o->timestamp = stamp;
      f->insert(o);
    }
    readEndFlag(a, what);
    out = f;
    return true;
  }
  out = a.ReadObject();
  if (!out) throw std::runtime_error("a null object");
  return true;
}
}  // namespace hmcl::obs
