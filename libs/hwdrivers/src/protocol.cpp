// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/hwdrivers/protocol.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the wire format is little-endian; this build writes host order");

namespace hmcl::hwdrivers::protocol
{
namespace
{
/** Appends and reads little-endian fields (host order, checked above). */
class Writer
{
 public:
  explicit Writer(std::vector<uint8_t>& b) : m_b(b) {}
  template <typename T>
  void put(T v)
  {
    const auto at = m_b.size();
    m_b.resize(at + sizeof(T));
    std::memcpy(m_b.data() + at, &v, sizeof(T));
  }
  void zeros(std::size_t n) { m_b.insert(m_b.end(), n, 0); }
  void pose(const Pose7& p)
  {
    for (double v : {p.x, p.y, p.z, p.qw, p.qx, p.qy, p.qz}) put(v);
  }
  void cov(const Cov21& c)
  {
    for (double v : c) put(v);
  }

 private:
  std::vector<uint8_t>& m_b;
};

class Reader
{
 public:
  Reader(const uint8_t* p, std::size_t n) : m_p(p), m_n(n) {}
  template <typename T>
  T get()
  {
    T v;
    std::memcpy(&v, m_p + m_at, sizeof(T));  // sizes checked before reading
    m_at += sizeof(T);
    return v;
  }
  void skip(std::size_t n) { m_at += n; }
  Pose7 pose()
  {
    Pose7 p;
    for (double* v : {&p.x, &p.y, &p.z, &p.qw, &p.qx, &p.qy, &p.qz}) *v = get<double>();
    return p;
  }
  Cov21 cov()
  {
    Cov21 c;
    for (double& v : c) v = get<double>();
    return c;
  }
  std::size_t at() const { return m_at; }

 private:
  const uint8_t* m_p;
  std::size_t m_n;
  std::size_t m_at = 0;
};

std::size_t payloadSize(MsgType t)
{
  switch (t)
  {
    case MsgType::State:
      return kStatePayload;
    case MsgType::Mocap:
      return kMocapPayload;
    case MsgType::Pose:
      return kPosePayload;
  }
  return 0;
}

bool finitePose(const Pose7& p, std::string* why)
{
  for (double v : {p.x, p.y, p.z, p.qw, p.qx, p.qy, p.qz})
    if (!std::isfinite(v))
    {
      if (why) *why = "non-finite pose";
      return false;
    }
  const double n = std::sqrt(p.qw * p.qw + p.qx * p.qx + p.qy * p.qy + p.qz * p.qz);
  if (std::abs(n - 1) > 1e-3)
  {
    if (why) *why = "quaternion norm " + std::to_string(n) + " is not 1";
    return false;
  }
  return true;
}

bool finiteCov(const Cov21& c, std::string* why)
{
  for (double v : c)
    if (!std::isfinite(v))
    {
      if (why) *why = "non-finite covariance";
      return false;
    }
  return true;
}
}  // namespace

const char* errorName(DecodeError e)
{
  static const char* names[kNumDecodeErrors] = {"none",        "bad_magic", "truncated",
                                                "bad_version", "bad_type",  "bad_length",
                                                "oversized",   "bad_crc",   "bad_value"};
  const auto i = std::size_t(e);
  return i < kNumDecodeErrors ? names[i] : "unknown";
}

uint32_t crc32(const uint8_t* data, std::size_t n, uint32_t crc)
{
  return uint32_t(::crc32_z(crc, data, n));
}

std::vector<uint8_t> encode(const Message& m)
{
  std::vector<uint8_t> b;
  b.reserve(kMaxDatagram);
  Writer w(b);
  for (uint8_t c : kMagic) w.put(c);
  w.put(kVersion);
  w.put(uint8_t(m.header.type));
  w.put(uint16_t(0));
  w.put(m.header.stream_id);
  w.put(m.header.seq);
  w.put(m.header.stamp_ns);
  w.put(uint32_t(payloadSize(m.header.type)));
  w.put(uint32_t(0));  // CRC, below
  if (const auto* s = std::get_if<StateMsg>(&m.body))
  {
    if (m.header.type != MsgType::State) throw std::invalid_argument("encode: type is not STATE");
    w.pose(s->pose);
    w.put(uint8_t(s->has_cov ? 1 : 0));
    w.zeros(3);
    w.cov(s->cov);
    for (const auto& f : s->feet)
    {
      for (float v : f.position) w.put(v);
      w.put(uint8_t(f.contact));
      w.put(uint8_t(f.ft_valid ? 1 : 0));
      w.zeros(2);
      w.put(f.normal_force);
      for (float v : f.ft) w.put(v);
    }
  }
  else if (const auto* mo = std::get_if<MocapMsg>(&m.body))
  {
    if (m.header.type != MsgType::Mocap) throw std::invalid_argument("encode: type is not MOCAP");
    w.pose(mo->pose);
  }
  else if (const auto* p = std::get_if<PoseMsg>(&m.body))
  {
    if (m.header.type != MsgType::Pose) throw std::invalid_argument("encode: type is not POSE");
    w.put(p->step);
    w.put(p->flags);
    w.put(p->touchdown_stamp_ns);
    w.pose(p->pose);
    w.cov(p->cov);
    w.put(p->std_xy);
    w.put(p->ess);
    w.zeros(8);
  }
  uint32_t crc = crc32(b.data(), 28);
  crc = crc32(b.data() + kHeaderSize, b.size() - kHeaderSize, crc);
  std::memcpy(b.data() + 28, &crc, 4);
  return b;
}

DecodeError decode(const uint8_t* data, std::size_t n, Message& out, std::string* why)
{
  auto fail = [&](DecodeError e, const std::string& d)
  {
    if (why) *why = d;
    return e;
  };
  if (n < 4 || std::memcmp(data, kMagic.data(), 4) != 0)
    return fail(DecodeError::BadMagic, "not an HMCL datagram");
  if (n < kHeaderSize)
    return fail(DecodeError::Truncated, std::to_string(n) + " bytes, shorter than the header");
  Reader r(data, n);
  r.skip(4);
  const auto version = r.get<uint8_t>();
  const auto type = r.get<uint8_t>();
  r.skip(2);
  if (version != kVersion)
    return fail(DecodeError::BadVersion, "version " + std::to_string(version) + ", expected 1");
  if (type < 1 || type > 3) return fail(DecodeError::BadType, "type " + std::to_string(type));
  out.header.type = MsgType(type);
  out.header.stream_id = r.get<uint32_t>();
  out.header.seq = r.get<uint32_t>();
  out.header.stamp_ns = r.get<int64_t>();
  const auto len = r.get<uint32_t>();
  const auto crcField = r.get<uint32_t>();
  const std::size_t expected = payloadSize(out.header.type);
  if (len != expected)
    return fail(DecodeError::BadLength,
                "payload length " + std::to_string(len) + ", expected " + std::to_string(expected));
  if (n < kHeaderSize + len)
    return fail(DecodeError::Truncated,
                std::to_string(n) + " bytes, expected " + std::to_string(kHeaderSize + len));
  if (n > kHeaderSize + len)
    return fail(DecodeError::Oversized,
                std::to_string(n) + " bytes, expected " + std::to_string(kHeaderSize + len));
  uint32_t crc = crc32(data, 28);
  crc = crc32(data + kHeaderSize, len, crc);
  if (crc != crcField) return fail(DecodeError::BadCrc, "CRC mismatch");

  std::string valueWhy;
  constexpr int64_t kMaxStamp = int64_t(1) << 62;  // stamps and their differences fit in i64
  if (out.header.stamp_ns < 0 || out.header.stamp_ns >= kMaxStamp)
    return fail(DecodeError::BadValue,
                "stamp " + std::to_string(out.header.stamp_ns) + " ns outside [0, 2^62)");
  switch (out.header.type)
  {
    case MsgType::State:
    {
      StateMsg s;
      s.pose = r.pose();
      const auto flags = r.get<uint8_t>();
      r.skip(3);
      s.has_cov = (flags & 1) != 0;
      s.cov = r.cov();
      if (!finitePose(s.pose, &valueWhy) || !finiteCov(s.cov, &valueWhy))
        return fail(DecodeError::BadValue, valueWhy);
      for (std::size_t f = 0; f < 4; ++f)
      {
        auto& fs = s.feet[f];
        for (float& v : fs.position) v = r.get<float>();
        const auto c = r.get<uint8_t>();
        const auto ftv = r.get<uint8_t>();
        r.skip(2);
        fs.normal_force = r.get<float>();
        for (float& v : fs.ft) v = r.get<float>();
        const std::string foot = "foot " + std::to_string(f) + ": ";
        if (c > 2 && c != 255)
          return fail(DecodeError::BadValue, foot + "contact " + std::to_string(c));
        if (ftv > 1) return fail(DecodeError::BadValue, foot + "ft_valid " + std::to_string(ftv));
        fs.contact = Contact(c);
        fs.ft_valid = ftv == 1;
        bool finite = std::isfinite(fs.normal_force);
        for (float v : fs.position) finite = finite && std::isfinite(v);
        for (float v : fs.ft) finite = finite && std::isfinite(v);
        if (!finite) return fail(DecodeError::BadValue, foot + "non-finite value");
      }
      out.body = s;
      break;
    }
    case MsgType::Mocap:
    {
      MocapMsg mo;
      mo.pose = r.pose();
      if (!finitePose(mo.pose, &valueWhy)) return fail(DecodeError::BadValue, valueWhy);
      out.body = mo;
      break;
    }
    case MsgType::Pose:
    {
      PoseMsg p;
      p.step = r.get<uint32_t>();
      p.flags = r.get<uint32_t>();
      p.touchdown_stamp_ns = r.get<int64_t>();
      p.pose = r.pose();
      p.cov = r.cov();
      p.std_xy = r.get<float>();
      p.ess = r.get<float>();
      if (!finitePose(p.pose, &valueWhy) || !finiteCov(p.cov, &valueWhy))
        return fail(DecodeError::BadValue, valueWhy);
      if (p.touchdown_stamp_ns < 0 || p.touchdown_stamp_ns >= kMaxStamp)
        return fail(DecodeError::BadValue, "touchdown stamp outside [0, 2^62)");
      if (!std::isfinite(p.std_xy) || !std::isfinite(p.ess))
        return fail(DecodeError::BadValue, "non-finite spread or ESS");
      out.body = p;
      break;
    }
  }
  return DecodeError::None;
}

// --- description lines (cross-language test vectors) ------------------------------------
namespace
{
std::string hex(double v)
{
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

void describePose(std::ostringstream& o, const Pose7& p)
{
  o << " x=" << hex(p.x) << " y=" << hex(p.y) << " z=" << hex(p.z) << " qw=" << hex(p.qw)
    << " qx=" << hex(p.qx) << " qy=" << hex(p.qy) << " qz=" << hex(p.qz);
}
void describeCov(std::ostringstream& o, const Cov21& c)
{
  for (std::size_t i = 0; i < c.size(); ++i) o << " c" << i << "=" << hex(c[i]);
}

class KeyValues
{
 public:
  explicit KeyValues(const std::string& line)
  {
    std::istringstream s(line);
    std::string tok;
    while (s >> tok)
    {
      const auto eq = tok.find('=');
      if (eq == std::string::npos || eq == 0)
        throw std::runtime_error("description: '" + tok + "' is not key=value");
      if (!m_kv.emplace(tok.substr(0, eq), tok.substr(eq + 1)).second)
        throw std::runtime_error("description: key '" + tok.substr(0, eq) + "' given twice");
    }
  }
  const std::string& raw(const std::string& k)
  {
    const auto it = m_kv.find(k);
    if (it == m_kv.end()) throw std::runtime_error("description: missing key '" + k + "'");
    m_used.emplace(k);
    return it->second;
  }
  double real(const std::string& k)
  {
    const std::string& v = raw(k);
    const auto d = hmcl::common::parseNumber(v);
    if (!d) throw std::runtime_error("description: key '" + k + "': '" + v + "' is not a number");
    return *d;
  }
  float real32(const std::string& k)
  {
    const double d = real(k);
    const float f = float(d);
    if (std::isfinite(d) && double(f) != d)
      throw std::runtime_error("description: key '" + k + "': not a float32 value");
    return f;
  }
  template <typename T>
  T integer(const std::string& k)
  {
    const std::string& v = raw(k);
    using L = std::numeric_limits<long long>;
    if (!hmcl::common::parseInteger(v, L::min(), L::max()))
      throw std::runtime_error("description: key '" + k + "': '" + v + "' is not an integer");
    const auto x = hmcl::common::parseInteger(v, (long long)std::numeric_limits<T>::min(),
                                              (long long)std::numeric_limits<T>::max());
    if (!x) throw std::runtime_error("description: key '" + k + "': " + v + " is out of range");
    return T(*x);
  }
  Pose7 pose()
  {
    return {real("x"), real("y"), real("z"), real("qw"), real("qx"), real("qy"), real("qz")};
  }
  Cov21 cov()
  {
    Cov21 c;
    for (std::size_t i = 0; i < c.size(); ++i) c[i] = real("c" + std::to_string(i));
    return c;
  }
  void checkAllUsed() const
  {
    for (const auto& [k, v] : m_kv)
      if (!m_used.count(k)) throw std::runtime_error("description: unknown key '" + k + "'");
  }

 private:
  std::map<std::string, std::string> m_kv;
  std::set<std::string> m_used;
};
}  // namespace

std::string describe(const Message& m)
{
  std::ostringstream o;
  static const char* typeNames[] = {"", "STATE", "MOCAP", "POSE"};
  o << "type=" << typeNames[int(m.header.type)] << " stream=" << m.header.stream_id
    << " seq=" << m.header.seq << " stamp=" << m.header.stamp_ns;
  if (const auto* s = std::get_if<StateMsg>(&m.body))
  {
    describePose(o, s->pose);
    o << " has_cov=" << int(s->has_cov);
    describeCov(o, s->cov);
    for (std::size_t f = 0; f < 4; ++f)
    {
      const auto& fs = s->feet[f];
      const std::string p = " f" + std::to_string(f) + "_";
      o << p << "px=" << hex(fs.position[0]) << p << "py=" << hex(fs.position[1]) << p
        << "pz=" << hex(fs.position[2]) << p << "contact=" << int(fs.contact) << p
        << "ftv=" << int(fs.ft_valid) << p << "fn=" << hex(fs.normal_force);
      for (std::size_t i = 0; i < 6; ++i) o << p << "ft" << i << "=" << hex(fs.ft[i]);
    }
  }
  else if (const auto* mo = std::get_if<MocapMsg>(&m.body))
    describePose(o, mo->pose);
  else if (const auto* p = std::get_if<PoseMsg>(&m.body))
  {
    o << " step=" << p->step << " flags=" << p->flags << " td_stamp=" << p->touchdown_stamp_ns;
    describePose(o, p->pose);
    describeCov(o, p->cov);
    o << " std_xy=" << hex(p->std_xy) << " ess=" << hex(p->ess);
  }
  return o.str();
}

Message parseDescription(const std::string& line)
{
  KeyValues kv(line);
  Message m;
  const std::string type = kv.raw("type");
  m.header.stream_id = kv.integer<uint32_t>("stream");
  m.header.seq = kv.integer<uint32_t>("seq");
  m.header.stamp_ns = kv.integer<int64_t>("stamp");
  if (type == "STATE")
  {
    m.header.type = MsgType::State;
    StateMsg s;
    s.pose = kv.pose();
    s.has_cov = kv.integer<int>("has_cov") != 0;
    s.cov = kv.cov();
    for (std::size_t f = 0; f < 4; ++f)
    {
      auto& fs = s.feet[f];
      const std::string p = "f" + std::to_string(f) + "_";
      fs.position = {kv.real32(p + "px"), kv.real32(p + "py"), kv.real32(p + "pz")};
      fs.contact = Contact(kv.integer<uint8_t>(p + "contact"));
      fs.ft_valid = kv.integer<int>(p + "ftv") != 0;
      fs.normal_force = kv.real32(p + "fn");
      for (std::size_t i = 0; i < 6; ++i) fs.ft[i] = kv.real32(p + "ft" + std::to_string(i));
    }
    m.body = s;
  }
  else if (type == "MOCAP")
  {
    m.header.type = MsgType::Mocap;
    m.body = MocapMsg{kv.pose()};
  }
  else if (type == "POSE")
  {
    m.header.type = MsgType::Pose;
    PoseMsg p;
    p.step = kv.integer<uint32_t>("step");
    p.flags = kv.integer<uint32_t>("flags");
    p.touchdown_stamp_ns = kv.integer<int64_t>("td_stamp");
    p.pose = kv.pose();
    p.cov = kv.cov();
    p.std_xy = kv.real32("std_xy");
    p.ess = kv.real32("ess");
    m.body = p;
  }
  else
    throw std::runtime_error("description: key 'type': '" + type + "' is not STATE, MOCAP or POSE");
  kv.checkAllUsed();
  return m;
}

}  // namespace hmcl::hwdrivers::protocol
