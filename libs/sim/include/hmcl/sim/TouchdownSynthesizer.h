// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/config/CConfigFileBase.h>
#include <mrpt/random/RandomGenerators.h>

#include <string>
#include <vector>

namespace hmcl::sim
{
/** Contact parameters of one material (config_ini/materials.ini). */
struct TMaterial
{
  std::string name;
  double stiffness = 3e4, damping = 300, hardening = 0, plastic = 0, friction = 0.7;
  double texture_amp = 0, texture_hz = 50, grain_amp = 0, grain_rate = 0, ring_amp = 0, ring_hz = 0;
  /** Loose or soft ground: the chance that a stance foot slides back as the robot pushes
   *  off, and the largest slide [m] (the leg odometry reads part of it as motion). */
  double slip_prob = 0, slip_max = 0;

  /** Depth [m] to which the sole sinks under a static `load` [N] in this contact model:
   *  load = stiffness d (1 + hardening d). */
  double staticSinkage(double load) const;
};

/** Per-touchdown conditions, drawn for every step. */
struct TTouchdownConditions
{
  double load = 85;             ///< [N] weight the foot takes
  double speed = 0.2;           ///< [m/s] vertical speed at touchdown
  double slide = 0.0;           ///< [m/s] tangential speed at touchdown (x)
  double slope_rad = 0.0;       ///< ground slope under the foot, about the sensor's x axis
  double duration = 0.8;        ///< [s] of the recorded touchdown
  double cop_x = 0, cop_y = 0;  ///< centre of pressure offset [m]
};

/** Synthesizes the 6-axis touchdown force/torque signal of a sensorized foot (sensor frame:
 *  z up through the sole) from a 1-DoF viscoelastic contact with depth hardening and
 *  plastic sinkage, Coulomb friction on the sliding foot, the slope tilting the force,
 *  surface texture vibration, granular impulses, impact ringing, and sensor noise and bias
 *  (doc/simulator.md, "Touchdown signals"). */
class TouchdownSynthesizer
{
 public:
  /** Reads [Materials] names/variation and one section per name; throws naming the key. */
  explicit TouchdownSynthesizer(const mrpt::config::CConfigFileBase& materials,
                                double rateHz = 400.0);
  const std::vector<TMaterial>& materials() const { return m_materials; }
  double rateHz() const { return m_rate; }

  /** Random but plausible conditions (load 60-110 N, speed 0.1-0.35 m/s, slopes up to
   *  12 deg, 0.25-1.5 s long). */
  TTouchdownConditions drawConditions(mrpt::random::CRandomGenerator& rng) const;
  /** One signal for material index `m` (its parameters varied by +-variation). */
  std::vector<hmcl::obs::TFTSample> synthesize(std::size_t m, const TTouchdownConditions& c,
                                               mrpt::random::CRandomGenerator& rng) const;

 private:
  std::vector<TMaterial> m_materials;
  double m_variation = 0.15, m_rate = 400;
};

/** `haptic-simulate --dataset N`: N touchdowns spread over the materials, written as a
 *  dataset directory (doc/dataset.md): index.csv + samples/NNNNNN.csv. Groups (trials of
 *  100 steps) keep a session's steps together for cross-validation. */
void write_touchdown_dataset(const TouchdownSynthesizer& s, std::size_t n, uint32_t seed,
                             const std::string& outDir);

}  // namespace hmcl::sim
