// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/pf/CHapticPF.h>
#include <mrpt/bayes/CParticleFilter.h>
#include <mrpt/maps/CMultiMetricMap.h>

#include <optional>
#include <vector>

namespace hmcl::pf
{
/** Initial belief: x_0^i ~ N(x_0, Sigma_0) (paper: 20 cm), or uniform over the map (a
 *  global start). */
struct TInitOptions : public mrpt::config::CLoadableOptions
{
  enum class Mode : uint8_t
  {
    Gaussian = 0,  ///< around x_0 (below), with the std's below
    Uniform = 1    ///< x, y, yaw uniform over `region` or the maps' extent; z from the floor
  };
  Mode mode = Mode::Gaussian;
  /** Uniform start: [xmin, xmax] x [ymin, ymax] [m] (default: the maps' extent). */
  std::optional<hmcl::maps::TPoseRegion> region;
  /** Take x_0 from the first ground-truth pose of the log (the paper bootstraps the
   *  robot-map pose with motion capture); otherwise from x, y, z, *_deg below. */
  bool from_ground_truth = true;
  double x = 0, y = 0, z = 0, yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  double std_xy = 0.20;            ///< [m]
  double std_z = 0.20;             ///< [m]
  double std_yaw_deg = 2.0;        ///< [deg]
  double std_rollpitch_deg = 0.5;  ///< [deg]
  /** World-frame offset added to x_0 [m, deg]: a deliberately wrong initial belief
   *  (paper Experiment 2: 10 cm in x and y). */
  double offset_x = 0, offset_y = 0, offset_z = 0, offset_yaw_deg = 0;

  mrpt::poses::CPose3D pose() const;
  /** `p` with the offsets applied. */
  mrpt::poses::CPose3D withOffset(const mrpt::poses::CPose3D& p) const;
  mrpt::math::CMatrixDouble66 covTangent() const;
  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s) override;
  void dumpToTextStream(std::ostream& out) const override;
};

/** How the reported pose x*_k is formed (paper Sec. 5.1). */
struct TEstimateOptions : public mrpt::config::CLoadableOptions
{
  /** When the particles' horizontal std sqrt((var_x + var_y)/2) exceeds this [m], only
   *  z of the reported pose is corrected; x, y and rotation follow the odometry. */
  double zonly_xy_std = 0.10;
  /** Several modes (THypothesis): the heaviest one's mean is reported when it holds at
   *  least this share of the weight and its own x-y spread is within zonly_xy_std; else
   *  the z-only policy applies. */
  double dominant_mode_weight = 0.9;
  /** X*_k older than this many steps follows the best particle's chain at the time it was
   *  frozen (fixed-lag ancestry; 0 = exact, memory particles x steps when no resampling). */
  int lineage_lag = 300;

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s) override;
  void dumpToTextStream(std::ostream& out) const override;
};

/** Every tunable of the localizer, as read from an ini file. */
struct TLocalizerOptions
{
  mrpt::bayes::CParticleFilter::TParticleFilterOptions pf;  ///< [PF_options]
  TMotionModelOptions motion;                               ///< [MotionModel]
  TInitOptions init;                                        ///< [Initialization]
  TEstimateOptions estimate;                                ///< [Estimate]
  /** [PF_options] adaptiveSampleSize = true: KLD-sampling with [KLD_options] (MRPT's keys
   *  and defaults). The filter does it itself (CHapticPF::kld); MRPT's is not used. */
  std::optional<mrpt::slam::TKLDParams> kld;
  TRecoveryOptions recovery;  ///< [Recovery]
  int threads = 1;            ///< [Execution] threads: per-particle work on this many threads

  /** Loads and validates all sections; throws naming the file/section/key. */
  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c);
  void dumpToTextStream(std::ostream& out) const;
};

/** What one step produced. */
struct TStepResult
{
  mrpt::poses::CPose3D estimate;  ///< reported pose x*_k
  mrpt::poses::CPose3D mean;      ///< weighted mean of the particles
  double std_x = 0, std_y = 0, std_z = 0;
  double std_yaw_deg = 0;       ///< circular std. dev. of the yaw, sqrt(-2 ln R)
  double std_xy = 0;            ///< sqrt((var_x + var_y) / 2)
  double ess = 0;               ///< normalized ESS before resampling, in (0, 1]
  double weights_variance = 0;  ///< variance of the linear weights before resampling
  bool resampled = false;
  bool zonly = false;         ///< the z-only policy was applied
  std::size_t particles = 0;  ///< after the step (KLD changes it at resamplings)
  /** The particle set's modes after the step, heaviest first (hypotheses.csv). */
  std::vector<THypothesis> hypotheses;
  /** the estimate is a mode's mean: the dominant one (the cloud is wider), or the heaviest
   *  at the step that adopted a rival */
  bool fromMode = false;
  TFitStats fit;  ///< lost detection and injection (TRecoveryOptions)
};

/** The haptic localizer: a CHapticPF run by mrpt::bayes::CParticleFilter, plus the
 *  paper's estimate policy and the best particle's trajectory X*_k. */
class CHapticLocalizer
{
 public:
  CHapticLocalizer(const TLocalizerOptions& opts, std::shared_ptr<const mrpt::maps::CMetricMap> map,
                   uint32_t seed);

  /** Allocates everything initialize() needs (the particle arrays, the lineage ring), so
   *  that the first step after it does not wait for memory. Optional. */
  void prepare() { m_pdf.prepare(std::size_t(m_opts.pf.sampleSize)); }
  /** Samples the initial particles around x0 and resets the trajectory. */
  void initialize(const mrpt::poses::CPose3D& x0);
  /** A global start: particles uniform over [Initialization] region or the maps' extent,
   *  their z from the feet of `first` (the first step's observations) on the floor. x0
   *  (what the estimate reports until the particles agree) is the region's centre at
   *  `z0`. */
  void initializeUniform(const mrpt::obs::CSensoryFrame& first, double z0 = 0);
  bool initialized() const { return m_initialized; }

  /** One four-point-support step: prediction with the odometry increment in `acts`,
   *  update with every observation in `sf`, resampling, estimate. */
  TStepResult step(const mrpt::obs::CActionCollection& acts, const mrpt::obs::CSensoryFrame& sf);

  /** X*_k: the past trajectory of the currently most likely particle, poses per step
   *  0..k (kept through resampling by the shared lineage). */
  std::vector<mrpt::poses::CPose3D> bestTrajectory() const;

  const CHapticPF& particles() const { return m_pdf; }
  /** A recovery burst at the next step, whatever the lost detector says (CHapticPF). */
  void forceBurst() { m_pdf.forceBurst(); }
  const TLocalizerOptions& options() const { return m_opts; }

 private:
  TLocalizerOptions m_opts;
  std::shared_ptr<const mrpt::maps::CMetricMap> m_map;
  CHapticPF m_pdf;
  mrpt::bayes::CParticleFilter m_pf;
  mrpt::poses::CPose3D m_lastEstimate;
  bool m_initialized = false;
};

}  // namespace hmcl::pf
