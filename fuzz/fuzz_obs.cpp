// SPDX-License-Identifier: BSD-3-Clause
// Target: one serialized observation of ours (CObservationFootContacts,
// CObservationTerrainClass) as MRPT's archive reads it from a rawlog: serializeFrom, then
// the description MRPT's tools print (rawlog-edit --info, RawLogViewer), validate(), and
// for a valid object a write / read round trip that gives the same bytes.
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/obs/registration.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/serialization/CArchive.h>

#include <cstring>
#include <sstream>

#include "fuzz_common.h"

namespace
{
using hmcl::obs::CObservationFootContacts;
using hmcl::obs::CObservationTerrainClass;

std::string bytesOf(const mrpt::serialization::CSerializable& o)
{
  mrpt::io::CMemoryStream m;
  mrpt::serialization::archiveFrom(m) << o;
  return std::string(static_cast<const char*>(m.getRawBufferData()), m.getTotalBytesCount());
}

mrpt::serialization::CSerializable::Ptr readObject(const std::string& bytes)
{
  mrpt::io::CMemoryStream m;
  m.assignMemoryNotOwn(bytes.data(), bytes.size());
  return mrpt::serialization::archiveFrom(m).ReadObject();
}

/** True if the archive's first object is of one of our classes (the rest of MRPT's classes
 *  are the rawlog target's). */
bool isOurs(const uint8_t* data, std::size_t size)
{
  if (size < 1 || !(data[0] & 0x80)) return false;
  const std::size_t len = data[0] & 0x7f;
  if (size < 1 + len) return false;
  const std::string name(reinterpret_cast<const char*>(data + 1), len);
  return name == "hmcl::obs::CObservationFootContacts" ||
         name == "hmcl::obs::CObservationTerrainClass";
}
}  // namespace

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  hmcl::obs::registerAllClasses();
  std::vector<Seed> s;
  for (const char* exp : {"exp1_short", "exp3_short"})
  {
    const auto steps = hmcl::localize::read_rawlog(std::string(HMCL_SOURCE_DIR) + "/rawlogs/" +
                                                   exp + "/run.rawlog");
    // the first step's contacts and the first with a touchdown signal (cut short: small seeds)
    bool signal = false;
    for (std::size_t k = 0; k < steps.size() && !signal; ++k)
      if (auto fc = steps[k].sf->getObservationByClass<CObservationFootContacts>())
      {
        signal = !fc->touchdownSignal.empty();
        if (k > 0 && !signal) continue;
        if (fc->touchdownSignal.size() > 40) fc->touchdownSignal.resize(40);
        s.emplace_back(std::string(exp) + "_step" + std::to_string(k) + ".bin", bytesOf(*fc));
      }
  }
  CObservationTerrainClass tc;
  tc.sensorLabel = "terrain";
  tc.classNames = {"gum", "carpet", "pvc"};
  tc.probabilities[0] = {0.7f, 0.2f, 0.1f};
  tc.probabilities[2] = {0.0f, 0.0f, 1.0f};
  tc.footPositions[0] = {0.3f, 0.2f, -0.5f};
  s.emplace_back("terrain_class.bin", bytesOf(tc));
  return s;
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  hmcl::obs::registerAllClasses();
  if (!isOurs(data, size)) return 0;
  const std::string in(reinterpret_cast<const char*>(data), size);
  mrpt::serialization::CSerializable::Ptr obj;
  try
  {
    obj = readObject(in);
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, "");
    return 0;
  }
  std::ostringstream text;
  auto* fc = dynamic_cast<CObservationFootContacts*>(obj.get());
  auto* tc = dynamic_cast<CObservationTerrainClass*>(obj.get());
  if (!fc && !tc) hmcl::fuzz::fail("read an object of another class");
  try
  {
    if (fc)
    {
      fc->getDescriptionAsText(text);
      fc->validate();
      fc->numContacts(true);
      fc->signalContact();
    }
    else
    {
      tc->getDescriptionAsText(text);
      tc->validate();
      for (std::size_t f = 0; f < hmcl::obs::kNumFeet; ++f) tc->argmax(f);
    }
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, fc ? "CObservationFootContacts" : "CObservationTerrainClass");
    return 0;
  }
  // a valid object writes what it read and reads back to the same object
  const std::string once = bytesOf(*obj);
  if (bytesOf(*readObject(once)) != once) hmcl::fuzz::fail("write / read round trip differs");
  return 0;
}
