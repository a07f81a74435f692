// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/hwdrivers/protocol.h>
#include <mrpt/random/RandomGenerators.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

namespace P = hmcl::hwdrivers::protocol;

namespace
{
P::Pose7 randomPose(mrpt::random::CRandomGenerator& r)
{
  P::Pose7 p{r.drawUniform(-50.0, 50.0),    r.drawUniform(-50.0, 50.0),
             r.drawUniform(-2.0, 2.0),      r.drawGaussian1D_normalized(),
             r.drawGaussian1D_normalized(), r.drawGaussian1D_normalized(),
             r.drawGaussian1D_normalized()};
  const double n = std::sqrt(p.qw * p.qw + p.qx * p.qx + p.qy * p.qy + p.qz * p.qz);
  p.qw /= n, p.qx /= n, p.qy /= n, p.qz /= n;
  return p;
}

P::Message randomMessage(mrpt::random::CRandomGenerator& r, int type)
{
  P::Message m;
  m.header.stream_id = r.drawUniform32bit();
  m.header.seq = r.drawUniform32bit();
  m.header.stamp_ns = int64_t(r.drawUniform32bit()) * 1000003;
  if (type == 0)
  {
    m.header.type = P::MsgType::State;
    P::StateMsg s;
    s.pose = randomPose(r);
    s.has_cov = r.drawUniform32bit() % 2;
    for (auto& c : s.cov) c = r.drawGaussian1D_normalized() * 1e-3;
    for (auto& f : s.feet)
    {
      for (auto& v : f.position) v = float(r.drawUniform(-0.6, 0.6));
      const P::Contact cs[] = {P::Contact::None, P::Contact::Standing, P::Contact::Probe,
                               P::Contact::Unknown};
      f.contact = cs[r.drawUniform32bit() % 4];
      f.ft_valid = r.drawUniform32bit() % 2;
      f.normal_force = float(r.drawUniform(0.0, 120.0));
      for (auto& v : f.ft) v = float(r.drawGaussian1D_normalized() * 30);
    }
    m.body = s;
  }
  else if (type == 1)
  {
    m.header.type = P::MsgType::Mocap;
    m.body = P::MocapMsg{randomPose(r)};
  }
  else
  {
    m.header.type = P::MsgType::Pose;
    P::PoseMsg p;
    p.step = r.drawUniform32bit();
    p.flags = r.drawUniform32bit() % 4;
    p.touchdown_stamp_ns = int64_t(r.drawUniform32bit()) << 20;
    p.pose = randomPose(r);
    for (auto& c : p.cov) c = r.drawGaussian1D_normalized();
    p.std_xy = float(r.drawUniform(0.0, 1.0));
    p.ess = float(r.drawUniform(0.0, 1.0));
    m.body = p;
  }
  return m;
}

/** Re-seals a datagram after an edit (a valid CRC), so a later check sees the edit. */
void reseal(std::vector<uint8_t>& d)
{
  uint32_t crc = P::crc32(d.data(), 28);
  if (d.size() > P::kHeaderSize) crc = P::crc32(d.data() + 32, d.size() - 32, crc);
  std::memcpy(d.data() + 28, &crc, 4);
}

P::DecodeError decodeOf(const std::vector<uint8_t>& d)
{
  P::Message m;
  return P::decode(d.data(), d.size(), m);
}
}  // namespace

TEST(Protocol, Crc32IsZlibsWithItsCheckValue)
{
  const char* s = "123456789";
  EXPECT_EQ(P::crc32(reinterpret_cast<const uint8_t*>(s), 9), 0xCBF43926u);
}

TEST(Protocol, TheDocumentedTestVector)
{
  // doc/protocol.md, "CRC": the MOCAP test vector, byte for byte, and its description line
  const auto m = P::parseDescription(
      "type=MOCAP stream=305419896 seq=0 stamp=1000000000 x=0x1.8p+0 y=-0x1p-1 z=0x1.2p-1 "
      "qw=0x1p+0 qx=0x0p+0 qy=0x0p+0 qz=0x0p+0");
  const std::vector<uint8_t> expected = {
      0x48, 0x4d, 0x43, 0x4c, 0x01, 0x02, 0x00, 0x00, 0x78, 0x56, 0x34, 0x12, 0x00, 0x00, 0x00,
      0x00, 0x00, 0xca, 0x9a, 0x3b, 0x00, 0x00, 0x00, 0x00, 0x38, 0x00, 0x00, 0x00, 0xf9, 0x4d,
      0xaa, 0x29, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf8, 0x3f, 0x00, 0x00, 0x00, 0x00, 0x00,
      0x00, 0xe0, 0xbf, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe2, 0x3f, 0x00, 0x00, 0x00, 0x00,
      0x00, 0x00, 0xf0, 0x3f, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00};
  EXPECT_EQ(P::encode(m), expected);
}

TEST(Protocol, RoundTripsEveryMessageTypeExactly)
{
  mrpt::random::CRandomGenerator r(3);
  for (int i = 0; i < 300; ++i)
  {
    const auto m = randomMessage(r, i % 3);
    const auto d = P::encode(m);
    const std::size_t sizes[] = {436, 88, 288};
    ASSERT_EQ(d.size(), sizes[i % 3]);
    P::Message back;
    std::string why;
    ASSERT_EQ(P::decode(d.data(), d.size(), back, &why), P::DecodeError::None) << why;
    EXPECT_EQ(P::describe(back), P::describe(m));
    EXPECT_EQ(P::encode(back), d);
    EXPECT_EQ(P::describe(P::parseDescription(P::describe(m))), P::describe(m));
  }
}

TEST(Protocol, HeaderFieldsAtTheDocumentedOffsets)
{
  P::Message m;
  m.header.type = P::MsgType::Mocap;
  m.header.stream_id = 0x11223344;
  m.header.seq = 0x55667788;
  m.header.stamp_ns = 0x0102030405060708;
  m.body = P::MocapMsg{P::Pose7{1.5, -2.0, 0.25, 1, 0, 0, 0}};
  const auto d = P::encode(m);
  EXPECT_EQ(std::string(d.begin(), d.begin() + 4), "HMCL");
  EXPECT_EQ(d[4], 1);
  EXPECT_EQ(d[5], 2);
  EXPECT_EQ(d[8], 0x44);   // stream id, little-endian
  EXPECT_EQ(d[12], 0x88);  // sequence
  EXPECT_EQ(d[16], 0x08);  // stamp
  EXPECT_EQ(d[24], 56);    // payload length
  double x;
  std::memcpy(&x, d.data() + 32, 8);
  EXPECT_EQ(x, 1.5);
}

TEST(Protocol, EveryMalformedDatagramIsRefusedWithItsReason)
{
  mrpt::random::CRandomGenerator r(5);
  for (int type = 0; type < 3; ++type)
  {
    const auto good = P::encode(randomMessage(r, type));
    // too short for the magic, or not the magic
    EXPECT_EQ(decodeOf({}), P::DecodeError::BadMagic);
    EXPECT_EQ(decodeOf({'H', 'M', 'C'}), P::DecodeError::BadMagic);
    auto d = good;
    d[1] = 'X';
    EXPECT_EQ(decodeOf(d), P::DecodeError::BadMagic);
    // every truncation from 4 bytes on
    for (std::size_t n = 4; n < good.size(); ++n)
      EXPECT_EQ(decodeOf({good.begin(), good.begin() + std::ptrdiff_t(n)}),
                P::DecodeError::Truncated)
          << n;
    d = good;
    d[4] = 2;
    EXPECT_EQ(decodeOf(d), P::DecodeError::BadVersion);
    d = good;
    d[5] = 9;
    EXPECT_EQ(decodeOf(d), P::DecodeError::BadType);
    d = good;
    d[24] += 1;
    EXPECT_EQ(decodeOf(d), P::DecodeError::BadLength);
    d = good;
    d.push_back(0);
    EXPECT_EQ(decodeOf(d), P::DecodeError::Oversized);
    for (std::size_t i = 0; i < good.size(); i += 7)
    {
      if (i >= 28 && i < 32) continue;  // the CRC field itself
      if (i < 8) continue;              // magic, version, type: their own checks
      if (i >= 24 && i < 28) continue;  // length
      d = good;
      d[i] ^= 0x20;
      EXPECT_EQ(decodeOf(d), P::DecodeError::BadCrc) << "byte " << i;
    }
    // values: a NaN in every 4-byte float position, sealed with a valid CRC
    const double nan = std::numeric_limits<double>::quiet_NaN();
    d = good;
    std::memcpy(d.data() + 32 + (type == 2 ? 16 : 0), &nan, 8);
    reseal(d);
    EXPECT_EQ(decodeOf(d), P::DecodeError::BadValue);
    // a quaternion that is not of unit norm
    d = good;
    const double two = 2.0;
    std::memcpy(d.data() + 32 + (type == 2 ? 16 : 0) + 24, &two, 8);
    reseal(d);
    EXPECT_EQ(decodeOf(d), P::DecodeError::BadValue);
  }
  // STATE: a NaN in every f32 of every foot, a bad contact byte, a bad ft_valid byte
  const auto good = P::encode(randomMessage(r, 0));
  for (std::size_t f = 0; f < 4; ++f)
  {
    const std::size_t base = 32 + 228 + 44 * f;
    for (std::size_t off : {0, 4, 8, 16, 20, 24, 28, 32, 36, 40})
    {
      auto d = good;
      const float nf = std::numeric_limits<float>::infinity();
      std::memcpy(d.data() + base + off, &nf, 4);
      reseal(d);
      EXPECT_EQ(decodeOf(d), P::DecodeError::BadValue) << "foot " << f << " +" << off;
    }
    auto d = good;
    d[base + 12] = 3;
    reseal(d);
    EXPECT_EQ(decodeOf(d), P::DecodeError::BadValue);
    d = good;
    d[base + 13] = 2;
    reseal(d);
    EXPECT_EQ(decodeOf(d), P::DecodeError::BadValue);
  }
  // covariance entries
  for (std::size_t i = 0; i < 21; ++i)
  {
    auto d = good;
    const double inf = std::numeric_limits<double>::infinity();
    std::memcpy(d.data() + 32 + 60 + 8 * i, &inf, 8);
    reseal(d);
    EXPECT_EQ(decodeOf(d), P::DecodeError::BadValue) << "cov " << i;
  }
}

TEST(Protocol, RandomBytesNeverCrashTheDecoder)
{
  mrpt::random::CRandomGenerator r(11);
  const auto good = P::encode(randomMessage(r, 0));
  std::array<std::size_t, P::kNumDecodeErrors> seen{};
  for (int i = 0; i < 20000; ++i)
  {
    auto d = good;
    // mostly a few bytes changed at any length; a quarter: payload bytes changed and the CRC
    // sealed again (the value checks decide)
    const bool sealed = i % 4 == 0;
    if (!sealed) d.resize(r.drawUniform32bit() % 600);
    for (std::size_t j = sealed ? P::kHeaderSize : 0; j < d.size(); ++j)
      if (j >= good.size() || r.drawUniform32bit() % (sealed ? 64 : 8) == 0)
        d[j] = uint8_t(r.drawUniform32bit());
    if (sealed) reseal(d);
    P::Message m;
    const auto e = P::decode(d.data(), d.size(), m);
    EXPECT_LE(int(e), int(P::DecodeError::BadValue));
    ++seen[std::size_t(e)];
    if (e == P::DecodeError::None)
    {
      // what was accepted is a message: it encodes to a datagram that decodes to itself
      const auto again = P::encode(m);
      P::Message back;
      ASSERT_EQ(P::decode(again.data(), again.size(), back), P::DecodeError::None);
      EXPECT_EQ(P::describe(back), P::describe(m));
    }
  }
  // the mutations reach the decoder's checks, and some datagrams pass them
  for (auto e : {P::DecodeError::None, P::DecodeError::BadMagic, P::DecodeError::Truncated,
                 P::DecodeError::Oversized, P::DecodeError::BadCrc, P::DecodeError::BadValue})
    EXPECT_GT(seen[std::size_t(e)], 0u) << P::errorName(e);
}

TEST(Protocol, DescriptionsRejectBadLines)
{
  mrpt::random::CRandomGenerator r(2);
  const std::string line = P::describe(randomMessage(r, 1));
  EXPECT_THROW(P::parseDescription(line + " extra=1"), std::runtime_error);
  EXPECT_THROW(P::parseDescription(line.substr(0, line.rfind(' '))), std::runtime_error);
  EXPECT_THROW(P::parseDescription("type=STATE stream=1"), std::runtime_error);
  EXPECT_THROW(P::parseDescription("type=FOO stream=1 seq=2 stamp=3"), std::runtime_error);
  EXPECT_THROW(
      P::parseDescription("type=MOCAP stream=-1 seq=2 stamp=3 x=0 y=0 z=0 qw=1 qx=0 qy=0 qz=0"),
      std::runtime_error);
}

/** The Python reference (doc/hmcl_protocol.py) and the C++ code agree byte for byte: each
 *  encodes the same messages, and each decodes the other's datagrams, malformed ones
 *  included (the same reason). */
TEST(Protocol, PythonReferenceAgrees)
{
  const std::string py = HMCL_PYTHON;
  const std::string ref = std::string(HMCL_SOURCE_DIR) + "/doc/hmcl_protocol.py";
  const auto dir = std::filesystem::temp_directory_path() / "hmcl_protocol_vectors";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "cpp");
  mrpt::random::CRandomGenerator r(17);
  std::vector<P::Message> msgs;
  {
    std::ofstream desc(dir / "messages.txt");
    for (int i = 0; i < 90; ++i)
    {
      msgs.push_back(randomMessage(r, i % 3));
      desc << P::describe(msgs.back()) << "\n";
    }
  }
  // C++ datagrams: the messages, then malformed ones of each kind
  std::vector<std::vector<uint8_t>> cpp;
  for (const auto& m : msgs) cpp.push_back(P::encode(m));
  std::vector<std::string> expectedErrors;
  {
    auto d = cpp[0];
    d.resize(100);
    cpp.push_back(d), expectedErrors.push_back("truncated");
    d = cpp[1];
    d[0] = 'x';
    cpp.push_back(d), expectedErrors.push_back("bad_magic");
    d = cpp[2];
    d[40] ^= 1;
    cpp.push_back(d), expectedErrors.push_back("bad_crc");
    d = cpp[0];
    d[4] = 7;
    cpp.push_back(d), expectedErrors.push_back("bad_version");
    d = cpp[1];
    d.push_back(1);
    cpp.push_back(d), expectedErrors.push_back("oversized");
    d = cpp[0];
    d[32 + 228 + 12] = 9;
    reseal(d);
    cpp.push_back(d), expectedErrors.push_back("bad_value");
  }
  for (std::size_t i = 0; i < cpp.size(); ++i)
  {
    char name[32];
    std::snprintf(name, sizeof name, "%04zu.bin", i);
    std::ofstream f(dir / "cpp" / name, std::ios::binary);
    f.write(reinterpret_cast<const char*>(cpp[i].data()), std::streamsize(cpp[i].size()));
  }
  const std::string q = "\"";
  const std::string enc = py + " " + ref + " encode " + q + (dir / "messages.txt").string() + q +
                          " " + q + (dir / "py").string() + q;
  ASSERT_EQ(std::system(enc.c_str()), 0) << enc;
  const std::string dec = py + " " + ref + " decode " + q + (dir / "cpp").string() + q + " " + q +
                          (dir / "decoded.txt").string() + q;
  ASSERT_EQ(std::system(dec.c_str()), 0) << dec;

  for (std::size_t i = 0; i < msgs.size(); ++i)
  {
    char name[32];
    std::snprintf(name, sizeof name, "%04zu.bin", i);
    std::ifstream f(dir / "py" / name, std::ios::binary);
    ASSERT_TRUE(f) << name;
    const std::vector<uint8_t> pyBytes((std::istreambuf_iterator<char>(f)),
                                       std::istreambuf_iterator<char>());
    EXPECT_EQ(pyBytes, cpp[i]) << "message " << i << " differs: " << P::describe(msgs[i]);
  }
  std::ifstream decoded(dir / "decoded.txt");
  std::string line;
  std::size_t i = 0;
  while (std::getline(decoded, line))
  {
    if (line.empty()) continue;
    if (i < msgs.size())
      EXPECT_EQ(P::describe(P::parseDescription(line)), P::describe(msgs[i])) << i;
    else
      EXPECT_EQ(line, "error=" + expectedErrors[i - msgs.size()]) << i;
    ++i;
  }
  EXPECT_EQ(i, cpp.size());
  std::filesystem::remove_all(dir);
}
