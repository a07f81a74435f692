// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/obs/CObservation.h>

#include <string>
#include <vector>

namespace hmcl::obs
{
/** Terrain-class probabilities per foot, as estimated by a terrain classifier from the
 *  touchdown force/torque signal (paper Sec. 4.4). `classNames` gives the order of the
 *  probability vectors; a foot without an estimate has an empty vector. */
class CObservationTerrainClass : public mrpt::obs::CObservation
{
  DEFINE_SERIALIZABLE(CObservationTerrainClass, hmcl::obs)

 public:
  CObservationTerrainClass() = default;

  std::vector<std::string> classNames;
  /** Per foot (LF, RF, LH, RH): probabilities over classNames, summing to 1, or empty. */
  std::array<std::vector<float>, kNumFeet> probabilities{};
  /** Per foot: where the classified contact is, in the sensor (base) frame [m], copied
   *  from the CObservationFootContacts of the same step, so a class map can weigh this
   *  observation on its own (paper eq. 7 needs the foot's x, y). */
  alignas(4) std::array<mrpt::math::TPoint3Df, kNumFeet> footPositions{};  // packed points
  mrpt::poses::CPose3D sensorPose;

  /** The most likely class of a foot, or -1 if it has no estimate. */
  int argmax(std::size_t foot) const;
  /** Throws naming the foot if a vector has the wrong size, a non-finite or negative
   *  value, or does not sum to 1 within 1e-3, or a position is not finite. */
  void validate() const;

  void getSensorPose(mrpt::poses::CPose3D& p) const override { p = sensorPose; }
  void setSensorPose(const mrpt::poses::CPose3D& p) override { sensorPose = p; }
  using mrpt::obs::CObservation::getSensorPose;
  using mrpt::obs::CObservation::setSensorPose;
  void getDescriptionAsText(std::ostream& o) const override;
};
}  // namespace hmcl::obs
