// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/obs/registration.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <sstream>

using hmcl::obs::CObservationFootContacts;

namespace
{
CObservationFootContacts::Ptr sample()
{
  auto o = CObservationFootContacts::Create();
  o->timestamp = mrpt::Clock::fromDouble(1600000123.25);
  o->sensorLabel = "feet";
  for (int f = 0; f < 4; ++f)
  {
    o->feet[f].position = {0.3f * f, -0.25f, -0.45f};
    o->feet[f].force = {1.0f, 2.0f, 70.0f + f};
    o->feet[f].contact = f != 2;
    o->feet[f].probe = f == 1;
  }
  o->touchdownFoot = 3;
  o->signalRateHz = 400;
  for (int k = 0; k < 37; ++k) o->touchdownSignal.push_back({float(k), 1, 2, 3, 4, float(-k)});
  return o;
}
}  // namespace

TEST(CObservationFootContacts, SerializationRoundTrip)
{
  hmcl::obs::registerAllClasses();
  const auto a = sample();
  mrpt::io::CMemoryStream buf;
  auto arch = mrpt::serialization::archiveFrom(buf);
  arch << *a;
  buf.Seek(0);
  auto obj = arch.ReadObject();
  auto b = std::dynamic_pointer_cast<CObservationFootContacts>(obj);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->timestamp, a->timestamp);
  EXPECT_EQ(b->sensorLabel, "feet");
  for (int f = 0; f < 4; ++f)
  {
    EXPECT_FLOAT_EQ(b->feet[f].position.x, a->feet[f].position.x);
    EXPECT_FLOAT_EQ(b->feet[f].force.z, a->feet[f].force.z);
    EXPECT_EQ(b->feet[f].contact, a->feet[f].contact);
    EXPECT_EQ(b->feet[f].probe, a->feet[f].probe);
  }
  EXPECT_EQ(b->touchdownFoot, 3);
  EXPECT_FLOAT_EQ(b->signalRateHz, 400.0f);
  ASSERT_EQ(b->touchdownSignal.size(), 37u);
  EXPECT_FLOAT_EQ(b->touchdownSignal[36][5], -36.0f);
  EXPECT_EQ(b->numContacts(), 3u);
  EXPECT_EQ(b->numContacts(true), 2u);
}

TEST(CObservationFootContacts, ValidateNamesTheBadField)
{
  auto a = sample();
  EXPECT_NO_THROW(a->validate());
  a->feet[1].position.z = std::nanf("");
  try
  {
    a->validate();
    FAIL();
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("position of foot RF"), std::string::npos) << e.what();
  }
  a = sample();
  a->touchdownFoot = 7;
  EXPECT_THROW(a->validate(), std::runtime_error);
}

TEST(CObservationFootContacts, DescriptionMentionsEveryFoot)
{
  std::ostringstream s;
  sample()->getDescriptionAsText(s);
  for (const char* n : {"LF", "RF", "LH", "RH", "37 samples"})
    EXPECT_NE(s.str().find(n), std::string::npos) << n;
}

TEST(CObservationFootContacts, CorruptSignalLengthIsRejected)
{
  const auto a = sample();
  a->touchdownSignal.clear();
  mrpt::io::CMemoryStream buf;
  auto arch = mrpt::serialization::archiveFrom(buf);
  arch << *a;
  // The signal length is the last uint32 written: make it absurd.
  auto* p = static_cast<uint8_t*>(buf.getRawBufferData()) + buf.getTotalBytesCount() - 4;
  p[3] = 0x7f;
  buf.Seek(0);
  EXPECT_ANY_THROW(arch.ReadObject());
}

TEST(CObservationTerrainClass, SerializationRoundTripAndValidation)
{
  hmcl::obs::registerAllClasses();
  hmcl::obs::CObservationTerrainClass a;
  a.classNames = {"gum", "carpet", "pvc"};
  a.probabilities[2] = {0.1f, 0.7f, 0.2f};
  EXPECT_EQ(a.argmax(2), 1);
  EXPECT_EQ(a.argmax(0), -1);
  EXPECT_NO_THROW(a.validate());
  mrpt::io::CMemoryStream buf;
  auto arch = mrpt::serialization::archiveFrom(buf);
  arch << a;
  buf.Seek(0);
  auto b = std::dynamic_pointer_cast<hmcl::obs::CObservationTerrainClass>(arch.ReadObject());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->classNames, a.classNames);
  EXPECT_EQ(b->probabilities[2], a.probabilities[2]);
  EXPECT_TRUE(b->probabilities[0].empty());
  b->probabilities[1] = {0.5f, 0.6f, 0.0f};
  try
  {
    b->validate();
    FAIL();
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("foot RF"), std::string::npos) << e.what();
  }
}
