// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/obs/archive_read.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <iomanip>
#include <stdexcept>

namespace hmcl::obs
{
IMPLEMENTS_SERIALIZABLE(CObservationTerrainClass, mrpt::obs::CObservation, hmcl::obs)

int CObservationTerrainClass::argmax(std::size_t foot) const
{
  const auto& p = probabilities.at(foot);
  if (p.empty()) return -1;
  std::size_t best = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (p[i] > p[best]) best = i;
  return int(best);
}

void CObservationTerrainClass::validate() const
{
  for (std::size_t f = 0; f < kNumFeet; ++f)
  {
    const auto& p = probabilities[f];
    if (p.empty()) continue;
    const std::string where = std::string("CObservationTerrainClass: foot ") + footName(f) + ": ";
    if (p.size() != classNames.size())
      throw std::runtime_error(where + std::to_string(p.size()) + " probabilities for " +
                               std::to_string(classNames.size()) + " classes");
    double sum = 0;
    for (float v : p)
    {
      if (!std::isfinite(v) || v < 0) throw std::runtime_error(where + "invalid probability");
      sum += v;
    }
    if (std::abs(sum - 1.0) > 1e-3)
      throw std::runtime_error(where + "probabilities sum to " + std::to_string(sum));
    const auto& q = footPositions[f];
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z))
      throw std::runtime_error(where + "non-finite foot position");
  }
}

uint8_t CObservationTerrainClass::serializeGetVersion() const
{
  return 1;  // v1 adds footPositions
}

void CObservationTerrainClass::serializeTo(mrpt::serialization::CArchive& out) const
{
  out << timestamp << sensorLabel << sensorPose;
  out.WriteAs<uint32_t>(uint32_t(classNames.size()));
  for (const auto& n : classNames) out << n;
  for (const auto& p : probabilities)
  {
    out.WriteAs<uint32_t>(uint32_t(p.size()));
    if (!p.empty()) out.WriteBufferFixEndianness(p.data(), p.size());
  }
  for (const auto& q : footPositions) out << q.x << q.y << q.z;
}

void CObservationTerrainClass::serializeFrom(mrpt::serialization::CArchive& in, uint8_t version)
{
  switch (version)
  {
    case 0:
    case 1:
    {
      in >> timestamp;
      sensorLabel = readString(in, kMaxLabel, "CObservationTerrainClass: sensor label");
      in >> sensorPose;
      const auto n = in.ReadAs<uint32_t>();
      if (n > 4096) throw std::runtime_error("CObservationTerrainClass: corrupt class count");
      classNames.resize(n);
      for (auto& s : classNames)
        s = readString(in, kMaxLabel, "CObservationTerrainClass: class name");
      for (auto& p : probabilities)
      {
        const auto m = in.ReadAs<uint32_t>();
        if (m != 0 && m != n)
          throw std::runtime_error("CObservationTerrainClass: corrupt probability vector");
        p.resize(m);
        if (m) in.ReadBufferFixEndianness(p.data(), m);
      }
      footPositions = {};
      if (version >= 1)
        for (auto& q : footPositions) in >> q.x >> q.y >> q.z;
    }
    break;
    default:
      MRPT_THROW_UNKNOWN_SERIALIZATION_VERSION(version);
  }
}

void CObservationTerrainClass::getDescriptionAsText(std::ostream& o) const
{
  CObservation::getDescriptionAsText(o);
  o << "Terrain class probabilities (" << classNames.size() << " classes):\n"
    << std::fixed << std::setprecision(3);
  for (std::size_t f = 0; f < kNumFeet; ++f)
  {
    o << "  " << footName(f) << ":";
    if (probabilities[f].empty()) o << " (none)";
    for (std::size_t i = 0; i < probabilities[f].size(); ++i)
      o << " " << classNames[i] << "=" << probabilities[f][i];
    if (!probabilities[f].empty())
      o << "  at (" << footPositions[f].x << ", " << footPositions[f].y << ", "
        << footPositions[f].z << ") m";
    o << "\n";
  }
}
}  // namespace hmcl::obs
