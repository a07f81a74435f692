// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/archive_read.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace hmcl::obs
{
IMPLEMENTS_SERIALIZABLE(CObservationFootContacts, mrpt::obs::CObservation, hmcl::obs)

const char* footName(std::size_t foot)
{
  static const char* names[kNumFeet] = {"LF", "RF", "LH", "RH"};
  return foot < kNumFeet ? names[foot] : "??";
}

std::size_t CObservationFootContacts::numContacts(bool excludeProbes) const
{
  std::size_t n = 0;
  for (const auto& f : feet)
  {
    if (f.contact && !(excludeProbes && f.probe)) ++n;
  }
  return n;
}

namespace
{
bool finite3(const mrpt::math::TPoint3Df& p)
{
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}
}  // namespace

void CObservationFootContacts::validate() const
{
  for (std::size_t i = 0; i < kNumFeet; ++i)
  {
    if (!finite3(feet[i].position))
      throw std::runtime_error(
          std::string("CObservationFootContacts: non-finite position of foot ") + footName(i));
    if (!finite3(feet[i].force))
      throw std::runtime_error(std::string("CObservationFootContacts: non-finite force of foot ") +
                               footName(i));
  }
  if (touchdownFoot < -1 || touchdownFoot >= static_cast<int8_t>(kNumFeet))
    throw std::runtime_error("CObservationFootContacts: touchdownFoot out of range: " +
                             std::to_string(touchdownFoot));
  if (signalFoot < -1 || signalFoot >= static_cast<int8_t>(kNumFeet))
    throw std::runtime_error("CObservationFootContacts: signalFoot out of range: " +
                             std::to_string(signalFoot));
  if (!finite3(signalPosition))
    throw std::runtime_error("CObservationFootContacts: non-finite signalPosition");
  if (!std::isfinite(signalRateHz) || signalRateHz < 0)
    throw std::runtime_error("CObservationFootContacts: invalid signalRateHz");
  for (std::size_t k = 0; k < touchdownSignal.size(); ++k)
    for (float v : touchdownSignal[k])
      if (!std::isfinite(v))
        throw std::runtime_error("CObservationFootContacts: non-finite touchdown signal sample " +
                                 std::to_string(k));
}

mrpt::math::TPoint3Df CObservationFootContacts::signalContact() const
{
  if (signalFoot >= 0) return signalPosition;
  if (touchdownFoot >= 0 && touchdownFoot < int8_t(kNumFeet))
    return feet[std::size_t(touchdownFoot)].position;
  return {0, 0, 0};
}

uint8_t CObservationFootContacts::serializeGetVersion() const
{
  return 1;
}

void CObservationFootContacts::serializeTo(mrpt::serialization::CArchive& out) const
{
  out << timestamp << sensorLabel << sensorPose;
  for (const auto& f : feet)
  {
    out << f.position.x << f.position.y << f.position.z;
    out << f.force.x << f.force.y << f.force.z;
    out << f.contact << f.probe;
  }
  out << touchdownFoot << signalRateHz;
  out.WriteAs<uint32_t>(static_cast<uint32_t>(touchdownSignal.size()));
  if (!touchdownSignal.empty())
    out.WriteBufferFixEndianness(touchdownSignal.front().data(), 6 * touchdownSignal.size());
  out << signalFoot << signalPosition.x << signalPosition.y << signalPosition.z << signalOnset;
}

void CObservationFootContacts::serializeFrom(mrpt::serialization::CArchive& in, uint8_t version)
{
  switch (version)
  {
    case 0:
    case 1:
    {
      in >> timestamp;
      sensorLabel = readString(in, kMaxLabel, "CObservationFootContacts: sensor label");
      in >> sensorPose;
      for (std::size_t i = 0; i < kNumFeet; ++i)
      {
        auto& f = feet[i];
        in >> f.position.x >> f.position.y >> f.position.z;
        in >> f.force.x >> f.force.y >> f.force.z;
        // written as one byte each; read as bytes, as any other value is no bool
        const auto contact = in.ReadAs<uint8_t>(), probe = in.ReadAs<uint8_t>();
        if (contact > 1 || probe > 1)
          throw std::runtime_error(std::string("CObservationFootContacts: corrupt contact flags "
                                               "of foot ") +
                                   footName(i));
        f.contact = contact == 1;
        f.probe = probe == 1;
      }
      in >> touchdownFoot >> signalRateHz;
      const auto n = in.ReadAs<uint32_t>();
      constexpr uint32_t kMaxSamples = 1u << 20;  // 1M samples: far beyond any touchdown
      if (n > kMaxSamples)
        throw std::runtime_error("CObservationFootContacts: corrupt touchdown signal length " +
                                 std::to_string(n));
      touchdownSignal.resize(n);
      if (n) in.ReadBufferFixEndianness(touchdownSignal.front().data(), 6 * std::size_t(n));
      signalFoot = -1;
      signalPosition = {0, 0, 0};
      signalOnset = {};
      if (version >= 1)
        in >> signalFoot >> signalPosition.x >> signalPosition.y >> signalPosition.z >> signalOnset;
    }
    break;
    default:
      MRPT_THROW_UNKNOWN_SERIALIZATION_VERSION(version);
  }
}

void CObservationFootContacts::getDescriptionAsText(std::ostream& o) const
{
  CObservation::getDescriptionAsText(o);
  o << "Foot contacts (base frame):\n";
  o << std::fixed << std::setprecision(4);
  for (std::size_t i = 0; i < kNumFeet; ++i)
  {
    const auto& f = feet[i];
    o << "  " << footName(i) << ": pos=[" << f.position.x << " " << f.position.y << " "
      << f.position.z << "] m  force=[" << f.force.x << " " << f.force.y << " " << f.force.z
      << "] N  contact=" << (f.contact ? 1 : 0) << (f.probe ? "  (probe)" : "") << "\n";
  }
  o << "Touchdown foot: "
    << (touchdownFoot >= 0 ? footName(static_cast<std::size_t>(touchdownFoot)) : "none") << "\n";
  o << "Touchdown F/T signal: " << touchdownSignal.size() << " samples x 6 @ " << signalRateHz
    << " Hz";
  if (signalFoot >= 0)
    o << ", of an earlier touchdown of " << footName(std::size_t(signalFoot)) << " at ["
      << signalPosition.x << " " << signalPosition.y << " " << signalPosition.z << "] m";
  o << "\n";
}

}  // namespace hmcl::obs
