// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/math/TPoint3D.h>
#include <mrpt/obs/CObservation.h>
#include <mrpt/poses/CPose3D.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace hmcl::obs
{
/** Foot order used everywhere in haptic-mcl (ANYmal convention). */
enum class Foot : uint8_t
{
  LF = 0,
  RF = 1,
  LH = 2,
  RH = 3
};
constexpr std::size_t kNumFeet = 4;
/** "LF", "RF", "LH", "RH". */
const char* footName(std::size_t foot);

/** State of one foot at a four-point-support instant. */
/** Aligned for its floats: MRPT packs TPoint3Df (#pragma pack 1), so an array of these
 *  structs would otherwise place later feet's coordinates at odd addresses. */
struct alignas(4) TFootState
{
  /** Contact point (sole) in the robot base frame [m], from forward kinematics. */
  mrpt::math::TPoint3Df position{0, 0, 0};
  /** Contact force on the foot in the base frame [N]. */
  mrpt::math::TPoint3Df force{0, 0, 0};
  /** Binary contact state (from inverse dynamics or the foot sensor). */
  bool contact = false;
  /** The foot is a probing contact (in the air relative to the support polygon,
   *  touching a vertical surface): weighed by 3D maps, not by floor maps. */
  bool probe = false;
};

/** One touchdown force/torque sample: Fx, Fy, Fz [N], Tx, Ty, Tz [N m]. */
using TFTSample = std::array<float, 6>;

/** The quadruped contact state Q_k (minus the pose, which travels as
 *  CActionRobotMovement3D) collected when the swinging foot touches down:
 *  positions, contact flags and forces of the four feet, which foot just landed and
 *  that foot's touchdown force/torque signal (variable length L x 6).
 *
 *  The sensor pose is the robot base frame (identity by default). */
class CObservationFootContacts : public mrpt::obs::CObservation
{
  DEFINE_SERIALIZABLE(CObservationFootContacts, hmcl::obs)

 public:
  CObservationFootContacts() = default;

  /** Feet in LF, RF, LH, RH order. */
  std::array<TFootState, kNumFeet> feet{};
  /** Index of the foot that just landed (0..3), or -1 if none. */
  int8_t touchdownFoot = -1;
  /** A touchdown F/T signal completed by this step, L samples (L may be 0): the landing
   *  foot's (signalFoot == -1) or, on a live robot, that of an earlier touchdown recorded
   *  until its lift-off (signalFoot >= 0). */
  std::vector<TFTSample> touchdownSignal;
  /** Sample rate of touchdownSignal [Hz]. */
  float signalRateHz = 0.0f;
  /** The foot whose touchdown the signal is, when it is not the landing foot's (-1). */
  int8_t signalFoot = -1;
  /** With signalFoot >= 0: where that touchdown's contact is, in this step's base frame
   *  [m] (the foothold carried by the odometry from its touchdown to this step). */
  alignas(4) mrpt::math::TPoint3Df signalPosition{0, 0, 0};
  /** With signalFoot >= 0: the onset time of that touchdown. */
  mrpt::Clock::time_point signalOnset{};
  /** Pose of the frame of `feet[*].position` relative to the robot base (identity). */
  mrpt::poses::CPose3D sensorPose;

  /** The foot of touchdownSignal (signalFoot, else touchdownFoot; -1 if none) and where its
   *  contact is in the base frame. */
  int signalFootIndex() const { return signalFoot >= 0 ? signalFoot : touchdownFoot; }
  mrpt::math::TPoint3Df signalContact() const;

  /** Number of feet with contact==true (and probe==false if `excludeProbes`). */
  std::size_t numContacts(bool excludeProbes = false) const;

  /** Throws std::runtime_error naming the field if any value is non-finite or the
   *  touchdown index is out of range. */
  void validate() const;

  void getSensorPose(mrpt::poses::CPose3D& out_sensorPose) const override
  {
    out_sensorPose = sensorPose;
  }
  void setSensorPose(const mrpt::poses::CPose3D& newSensorPose) override
  {
    sensorPose = newSensorPose;
  }
  using mrpt::obs::CObservation::getSensorPose;
  using mrpt::obs::CObservation::setSensorPose;
  void getDescriptionAsText(std::ostream& o) const override;
};

}  // namespace hmcl::obs
