// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/maps/BatchLikelihood.h>
#include <hmcl/obs/increment_cov.h>
#include <hmcl/pf/LineageStore.h>
#include <hmcl/pf/LostDetector.h>
#include <hmcl/pf/MotionModel.h>
#include <hmcl/pf/RivalTest.h>
#include <mrpt/bayes/CParticleFilter.h>
#include <mrpt/bayes/CParticleFilterCapable.h>
#include <mrpt/config/CLoadableOptions.h>
#include <mrpt/maps/CMetricMap.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/math/TPose3D.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/slam/TKLDParams.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

namespace hmcl::pf
{
/** Lost detection and recovery. l_k, the log of the mean observation likelihood of a step
 *  under the predicted cloud, has a long-term mean and spread (exponential averages with
 *  `alpha_slow`). A step is surprising when l_k falls more than `surprise` spreads below
 *  that mean. The filter is lost when the short-term share of surprising steps (an
 *  exponential average with `alpha_fast`) exceeds their long-term share (`alpha_slow`) by
 *  more than `margin`: augmented MCL's fast-against-slow test (nav2 AMCL's
 *  recovery_alpha_slow/fast), on the rate of bad fits instead of the mean likelihood. l_k
 *  is heavy-tailed (a foot on an edge costs a few nats once), so one bad step moves its
 *  fast mean as much as a persistent misfit does; a persistent misfit raises the rate.
 *  After `warmup` the mean and spread learn from deviations winsorized at `surprise`
 *  spreads, so that a lost cloud's misfits do not widen the spread until none is surprising.
 *
 *  When lost, a burst of `particles` new particles is drawn from the maps' proposals for the
 *  step's observations (a class map: where the touchdown foot's class is; an elevation map:
 *  where the floor is known), `uniform_share` of them uniformly over the region; each
 *  proposal's candidates are importance-resampled by L / q. The burst is a rival
 *  hypothesis ("the robot is elsewhere"), a particle set of its own run beside the tracked
 *  one, which it never touches: the reported pose keeps following the tracked particles.
 *  A sequential probability ratio test decides between them: the log-odds of the rival
 *  start at log(max_share / (1 - max_share)) and add, at every later step, the rival's l_k
 *  less the tracked set's (the log Bayes factor of the step's observations). When they have
 *  stayed at `accept` nats or more for `hold` steps in a row and are no lower than `hold`
 *  steps before (and the test has run at least `min_steps` steps), the rival replaces the
 *  tracked particles; at -`reject` nats, or after `max_steps` steps undecided, it is
 *  dropped, and the tracked particles go on as if no burst had happened. KLD-sampling (the
 *  configured one, else MRPT's defaults) shrinks the rival to the tracked count as its
 *  particles agree. No new burst starts while a rival lives. */
struct TRecoveryOptions : public mrpt::config::CLoadableOptions
{
  bool enabled = false;
  double alpha_slow = 0.01;    ///< per step: l_k's mean and spread, the long-term share
  double alpha_fast = 0.05;    ///< per step: the short-term share of surprising steps
  double surprise = 3.0;       ///< [spreads of l_k] below its mean: a surprising step
  double margin = 0.15;        ///< short-term share over the long-term one when lost
  double max_share = 0.2;      ///< the rival's prior probability (its log-odds' start)
  double uniform_share = 0.2;  ///< of the injected that are not local
  /** Of the injected: drawn around the tracked particles, moved by N(0, local_xy^2) in x, y
   *  and N(0, local_yaw_deg^2) in yaw, so the rival holds the tracked set's neighbourhood
   *  and wins only where it explains the feet better than both (0: none). */
  double local_share = 0.5;
  double local_xy = 1.0;           ///< [m]
  double local_yaw_deg = 30.0;     ///< [deg]
  int candidates = 4;              ///< drawn per injected particle
  std::size_t particles = 100000;  ///< in the rival when drawn (at least the tracked count)
  int warmup = 10;                 ///< steps after a reset before injecting
  double accept = 10.0;            ///< [nats] the rival's log-odds at which it is adopted ...
  int hold = 10;                   ///< ... once they have stayed there this many steps,
                                   ///< ending no lower than they began
  double reject = 8.0;             ///< [nats] ... at minus which it is dropped
  int min_steps = 30;              ///< steps of the test before a rival can be adopted
  int max_steps = 150;             ///< steps after which an undecided rival is dropped
  /** Where new particles go (and a uniform start): [x0, x1] x [y0, y1] [m]; when not
   *  given, the maps' extent. */
  std::optional<hmcl::maps::TPoseRegion> region;

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s) override;
  void dumpToTextStream(std::ostream& out) const override;
};

/** `key = xmin,xmax,ymin,ymax` [m] of section `s`, or `def` when absent; throws naming the
 *  file, section and key when malformed. */
std::optional<hmcl::maps::TPoseRegion> readRegion(
    const mrpt::config::CConfigFileBase& c, const std::string& s, const std::string& key,
    const std::optional<hmcl::maps::TPoseRegion>& def);

/** How well the observations fit the cloud, per step (TRecoveryOptions). */
struct TFitStats
{
  double logLik = 0;          ///< l_k: log mean observation likelihood (NaN: no observation)
  double mean = 0, sd = 0;    ///< l_k's long-term mean and spread (before this step)
  bool surprising = false;    ///< l_k < mean - surprise * sd
  double slow = 0, fast = 0;  ///< long- and short-term shares of surprising steps
  bool burst = false;         ///< the detector fired at this step (a rival was drawn)
  std::size_t injected = 0;   ///< the rival's particles drawn at this step
  std::size_t rival = 0;      ///< the rival's particles after the step (0: none)
  double rivalLogOdds = 0;    ///< the rival's log-odds after the step (with a rival)
  bool adopted = false;       ///< the rival replaced the tracked particles at this step
  bool dropped = false;       ///< the rival was dropped at this step
};

/** How the filter reads an odometry increment's covariance (hmcl/obs/increment_cov.h). */
using hmcl::obs::covToTangent;

/** What the particles said at the last step, before any resampling: weighted moments from
 *  the normalized weights (largest = 1), combined exactly over the chunks. */
struct TParticleStats
{
  double ess = 0;              ///< normalized ESS in (0, 1]
  double weightsVariance = 0;  ///< variance of the linear weights (as MRPT's stats)
  mrpt::poses::CPose3D mean;   ///< weighted mean (rotation: MRPT's SO(3) average)
  double var_x = 0, var_y = 0, var_z = 0;
  double std_yaw = 0;    ///< circular std. dev. of the yaw [rad]
  std::size_t best = 0;  ///< index of the most likely particle
};

/** One mode of the particle set: a connected group of occupied (x, y, yaw) cells. */
struct THypothesis
{
  double weight = 0;             ///< share of the total weight, in (0, 1]
  std::size_t particles = 0;     ///< in the mode (with a strided search: estimated)
  double x = 0, y = 0, yaw = 0;  ///< weighted mean [m, rad]
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  ///< of (x, y, yaw) [m, rad]
  double stdXY() const { return std::sqrt(0.5 * (cov(0, 0) + cov(1, 1))); }
};
/** Options of the modes' search: cells of `cell_xy` [m] and `cell_yaw_deg`, neighbours
 *  (26-connected, the yaw wrapping) joined; modes under `min_weight` dropped. The search
 *  looks at every k-th particle, k the smallest that leaves at most `max_particles` of them
 *  (0: all): its cost is bounded whatever the particle count. */
struct THypothesisOptions
{
  double cell_xy = 0.25;
  double cell_yaw_deg = 30;
  double min_weight = 0.01;
  std::size_t max_particles = 32768;
};

/** The haptic particle filter's particle set, run by mrpt::bayes::CParticleFilter
 *  (pfStandardProposal): odometry-driven prediction in the tangent space and weights
 *  from a CMetricMap (a CMultiMetricMap sums every map's log-likelihood, so HL-G /
 *  HL-GC / 3D probing are chosen by the maps declared in the ini).
 *
 *  The particles are a structure of arrays (position, unit quaternion, the marginalized
 *  vertical covariance, log-weight, lineage id), processed in chunks of kChunk: each chunk
 *  is predicted and weighed by the vectorized kernels (hmcl::kernels), and every map that
 *  implements hmcl::maps::IBatchLikelihood weighs a chunk in one call; any other map is
 *  asked pose by pose through MRPT's computeObservationLikelihood. */
class CHapticPF : public mrpt::bayes::CParticleFilterCapable
{
 public:
  CHapticPF() = default;

  /** The map that weighs observations (not owned). */
  const mrpt::maps::CMetricMap* map = nullptr;
  TMotionModelOptions motion;

  /** Seeds the prediction noise (resampling uses MRPT's global generator). Each step draws
   *  from one stream per chunk of kChunk particles, seeded by (seed, step, chunk). */
  void seed(uint32_t s)
  {
    m_seed = s;
    m_rng.randomize(s);
  }
  static constexpr std::size_t kChunk = 1024;
  /** Threads for the per-particle work (OpenMP); the result does not depend on it. */
  int threads = 1;
  /** Fixed-lag ancestry: history older than this many steps is kept along the best
   *  particle's chain only (at each collection), so lineage memory is about particles x lag
   *  + steps instead of particles x steps when resampling is rare. 0 = keep it all. */
  uint32_t lineageLag = 0;
  /** With a lag: the ring of recent steps takes at most this many bytes, holding
   *  min(lag + 1, budget / (32 bytes x particles) - 1) steps plus the one being written
   *  (512 MiB: 1676 steps of 10k particles, 166 of 100k). */
  std::size_t lineageBudgetBytes = std::size_t(512) << 20;

  /** Allocates (and touches) the arrays and the lineage ring for N particles, which
   *  resetGaussian() with N then reuses: a live run does it before the robot's first step
   *  (at 20k particles the ring is ~190 MB). */
  void prepare(std::size_t N);

  /** N particles from N(mean, cov) with cov in tangent order [x y z rx ry rz], equal
   *  weights, lineage restarted at step 0. */
  void resetGaussian(const mrpt::poses::CPose3D& mean,
                     const mrpt::math::CMatrixDouble66& covTangent, std::size_t N);

  /** N particles uniform in x, y and yaw over `region` (default: the recovery region, else
   *  the maps' extent), equal weights. z puts the standing feet of `first` (the first step's
   *  observations) on the floor at level attitude, or the floor under the base plus
   *  `z` when there are none; roll and pitch are 0. The vertical components keep the
   *  spread of `covTangent` (z, rx, ry). Throws when no map knows any place. */
  void resetUniform(std::size_t N, const mrpt::obs::CSensoryFrame* first,
                    const mrpt::math::CMatrixDouble66& covTangent, double z = 0,
                    const std::optional<hmcl::maps::TPoseRegion>& region = std::nullopt);

  /** KLD-sampling (Fox 2003), with MRPT's parameters and bound: when set, every resampling
   *  draws N = round(chi2inv(1 - delta, k - 1) / (2 epsilon)) particles, clamped to
   *  [KLD_minSampleSize, KLD_maxSampleSize], k being the bins (KLD_binSize_XY in x and y,
   *  KLD_binSize_PHI in yaw) that a systematic resampling of the current size occupies
   *  (counted until there are enough for KLD_maxSampleSize); a step also resamples
   *  (whatever the ESS) when N falls below half the count. */
  std::optional<mrpt::slam::TKLDParams> kld;
  TRecoveryOptions recovery;
  const TFitStats& fit() const { return m_fit; }
  /** The detector fires at the next step whatever it measures (with recovery enabled and no
   *  rival alive): a false alarm on purpose, for tests and tools. */
  void forceBurst() { m_forceBurst = true; }
  /** The recovery burst's rival particle set, while one lives (TRecoveryOptions). */
  const CHapticPF* rival() const { return m_rival.get(); }

  /** Number of prediction/update steps done since the reset. */
  uint32_t stepCount() const { return m_step; }

  // --- the particles ------------------------------------------------------------------
  std::size_t size() const { return m_logw.size(); }
  mrpt::poses::CPose3D pose(std::size_t i) const;
  double logWeight(std::size_t i) const { return m_logw[i] + m_shift; }
  /** Particle i's newest node: an id in lineage(), or with a lag its index in the newest
   *  step of lineageWindow(). */
  LineageStore::Id lineageId(std::size_t i) const { return m_lin[i]; }
  /** Covariance of particle i's marginalized (z, rotation about world x, about world y). */
  Eigen::Matrix3d verticalCov(std::size_t i) const;
  /** Overwrites particle i (tests, tools). */
  void setParticle(std::size_t i, const mrpt::poses::CPose3D& p, double logw,
                   const Eigen::Matrix3d& vcov = Eigen::Matrix3d::Zero());
  /** Statistics of the last step (before resampling). */
  const TParticleStats& lastStats() const { return m_stats; }
  /** Whether the last executeOn() resampled. */
  bool resampledLastStep() const { return m_resampled; }

  /** A systematic resampling of the current weights to n draws at offset u0 in [0, 1):
   *  sorted particle indices, particle i drawn floor(n w_i) or ceil(n w_i) times. The draw
   *  of KLD-sampling and of a burst; the same for any thread count. */
  const std::vector<std::size_t>& systematicDraw(std::size_t n, double u0)
  {
    return systematic(n, u0, nullptr);
  }

  /** nc poses (x, y, yaw) around this set's particles drawn by weight (systematic, from a
   *  stream seeded by `seed`), moved by Gaussian noise of sxy [m] and syaw [rad]: the local
   *  part of a recovery burst; logq = 0 (the proposal is that part's prior). */
  void drawAround(std::size_t nc, uint64_t seed, double sxy, double syaw, double* x, double* y,
                  double* yaw, double* logq) const;

  /** The modes of the current particle set, heaviest first. */
  std::vector<THypothesis> hypotheses(const THypothesisOptions& o = {}) const;

  /** Trajectory X_k of particle i: its pose at every step since the reset (with a lag,
   *  steps older than the lag follow the trunk). */
  std::vector<mrpt::math::TPose3D> trajectory(std::size_t i) const;
  /** Exact ancestry (lineageLag = 0): the pooled, collected store. */
  const LineageStore& lineage() const { return m_lineage; }
  /** Fixed lag: the ring of recent steps and the trunk. */
  const LineageWindow& lineageWindow() const { return m_window; }
  /** Memory held by the trajectory ancestry [bytes], and its node count. */
  std::size_t lineageBytes() const
  {
    return lineageLag > 0 ? m_window.capacityBytes() : m_lineage.capacityBytes();
  }
  std::size_t lineageNodes() const { return lineageLag > 0 ? m_window.nodes() : m_lineage.size(); }

  // --- CParticleFilterCapable -----------------------------------------------------------
  double getW(size_t i) const override { return m_logw[i] + m_shift; }
  void setW(size_t i, double w) override
  {
    applyShift();
    m_logw[i] = w;
    m_essValid = m_extremaValid = false;
    m_logMass = std::numeric_limits<double>::quiet_NaN();  // recomputed by the next step
  }
  size_t particlesCount() const override { return m_logw.size(); }
  double normalizeWeights(double* out_max_log_w = nullptr) override;
  double ESS() const override;
  /** Replaces the particles by the copies in `indx` and resets every weight to equal.
   *  MRPT 2.5.8's CParticleFilterCapable::performResampling() resets the weights only
   *  for an explicit output count, so with the default the survivors kept their old
   *  weights: counted twice, they collapsed the cloud. Resetting here is always right:
   *  substitution is only used by resampling. */
  void performSubstitution(const std::vector<size_t>& indx) override;

  /** Log-likelihood of every observation in `sf` at `pose`, summed (0 if no map). */
  double observationLogLikelihood(const mrpt::obs::CSensoryFrame& sf,
                                  const mrpt::poses::CPose3D& pose) const;

 protected:
  void prediction_and_update_pfStandardProposal(
      const mrpt::obs::CActionCollection* action, const mrpt::obs::CSensoryFrame* observation,
      const mrpt::bayes::CParticleFilter::TParticleFilterOptions& PF_options) override;

 private:
  mrpt::random::CRandomGenerator m_rng{0u};  ///< initial sampling
  uint32_t m_seed = 0;
  /** Whether z, roll and pitch are marginalized against `vertical`. */
  bool marginalizes(const hmcl::maps::TMapSet& maps) const;
  /** The initial vertical covariance of new particles (from the last reset). */
  Eigen::Matrix3d m_V0 = Eigen::Matrix3d::Zero();
  /** The x-y box of the cloud after the last prediction (valid while m_boxValid). */
  double m_box[4] = {0, 0, 0, 0};
  bool m_boxValid = false;
  /** log of the sum of the linear weights exp(getW(i)): the prior's mass at the next step
   *  (NaN: to be recomputed). */
  double m_logMass = 0;
  /** Step 0 of the particles just written: lineage, statistics, fit. */
  void restart(const mrpt::poses::CPose3D& mean);
  TFitStats m_fit;
  LostDetector m_lost;
  /** One step's weighing, as the chunk loop does it, for other poses (new particles). */
  struct StepModel;
  /** A chunk's (kChunk particles') largest log-weight and the sum of exp(logw - that),
   *  summed in index order. */
  struct TChunkMass
  {
    double maxLogW = -HUGE_VAL, sum = 0;
  };
  /** Resamples at the step's end, from the filter's own stream: to a KLD count (the
   *  configured KLD, or MRPT's defaults while a burst shrinks), or, for a rival, when the ESS
   *  falls below `beta`; returns whether it resampled. `mass`: the current weights' chunk
   *  masses when known (the step's weighting pass). */
  bool resampleAtEnd(double beta, const std::vector<TChunkMass>* mass);
  /** A rival resamples itself (the tracked set is resampled by MRPT's executeOn). */
  bool m_ownResampling = false;
  /** Systematic resampling of the current weights to n draws (sorted indices, in m_idx);
   *  `mass`: as resampleAtEnd's, else computed. */
  const std::vector<std::size_t>& systematic(std::size_t n, double u0,
                                             const std::vector<TChunkMass>* mass);
  /** Scratch of the resampling steps, kept from step to step (fresh pages are what a large
   *  allocation costs most): systematic()'s chunk masses and draws, kldBins()' cells. */
  std::vector<TChunkMass> m_mass;
  hmcl::kernels::AlignedVector<double> m_binKey;
  std::vector<std::size_t> m_idx;
  /** KLD bins occupied by the particles at `idx`, counted up to at least `enough` (all when
   *  fewer). */
  std::size_t kldBins(const std::vector<std::size_t>& idx, const mrpt::slam::TKLDParams& k,
                      std::size_t enough = ~std::size_t(0));
  /** The fewest bins whose KLD count reaches KLD_maxSampleSize. */
  static std::size_t kldBinsEnough(const mrpt::slam::TKLDParams& k);
  /** The largest of m_logw (the step's when still valid; m_logw not empty). */
  double largestLogW() const;
  /** The particles' x and y ranges (the step's box when still valid). */
  void cloudBox(double x[2], double y[2]) const;
  /** A recovery burst is shrinking (no new one starts); the count it shrinks back to. */
  bool m_burst = false;
  std::size_t m_baseCount = 0;
  /** Draws `n` new particles from the maps' proposals (and uniformly), importance-resampled
   *  by the step's likelihood, into the arrays from index `at`. */
  void inject(const StepModel& sm, std::size_t at, std::size_t n,
              const CHapticPF* around = nullptr);
  /** The recovery burst's rival and its sequential test. */
  std::unique_ptr<CHapticPF> m_rival;
  RivalTest m_rivalTest;
  bool m_forceBurst = false;
  /** Added to the height of injected particles over the floor under the feet (a rival: the
   *  tracked set's). */
  double m_injectDz = 0;
  /** The weighted mean of the particles' vertical covariance (m_V0 when there are none). */
  Eigen::Matrix3d meanVerticalCov() const;
  /** A rival of max(recovery.particles, size()) particles drawn for this step's
   *  observations, seeded by (seed, step). */
  void spawnRival(const StepModel& sm);
  /** The rival's step beside the tracked set's, the test, and its verdict. `action`,
   *  `observation`, `opts`: the step's. `bestLin`: the lineage id of the tracked set's most
   *  likely particle this step, the past of an adopted rival's particles. */
  void testRival(const mrpt::obs::CActionCollection* action,
                 const mrpt::obs::CSensoryFrame* observation,
                 const mrpt::bayes::CParticleFilter::TParticleFilterOptions& opts,
                 LineageStore::Id bestLin);
  /** The rival's particles, weights and statistics become the tracked set's. */
  void adoptRival(LineageStore::Id bestLin);
  uint32_t m_step = 0;
  LineageStore m_lineage;
  LineageWindow m_window;
  /** Pose fields: 0-2 x y z, 3-6 qw qx qy qz. */
  static constexpr int kFields = 7;
  hmcl::kernels::AlignedVector<double> m_f[kFields], m_swap[kFields];
  /** The vertical covariance P00 P01 P02 P11 P12 P22, single precision (the vertical update
   *  works in float; cm and mrad variances are far inside its range). */
  hmcl::kernels::AlignedVector<float> m_P[6], m_Pswap[6];
  hmcl::kernels::AlignedVector<double> m_logw;
  /** The log-weights are m_logw + m_shift: normalizeWeights() only sets the shift, which the
   *  next step adds chunk by chunk as it updates the weights (no pass of its own). */
  double m_shift = 0;
  /** The extrema of m_logw from the last step's weighting pass, while valid. */
  double m_maxLogW = 0, m_minLogW = 0;
  bool m_extremaValid = false;
  /** Folds a pending shift into m_logw. */
  void applyShift();
  std::vector<LineageStore::Id> m_lin, m_linSwap;
  TParticleStats m_stats;
  /** The ESS of the current weights, while m_essValid (m_stats.ess stays the step's, before
   *  it resampled). */
  double m_ess = 0;
  bool m_essValid = false, m_resampled = false;
  double m_ref[3] = {0, 0, 0};  ///< moments' reference point (the last mean)
  void resize(std::size_t n);
  /** Exact store (lineageLag = 0): appends this step's node of every particle; collects
   *  unreachable nodes when the pool has grown by half since the last collection. (With a
   *  lag the chunk loop writes the ring.) */
  void extendLineage();
  /** sm.region: where every predicted base falls, the cloud's box (m_box, computed when
   *  stale) grown by the increment and the largest translation noise of `pp`. */
  void growRegion(const hmcl::kernels::TPredictParams& pp, StepModel& sm);
  /** The per-particle work of a step, in chunks of kChunk particles (OpenMP): the last
   *  normalization's `shift` applied, the prediction by `pp` from each chunk's own stream
   *  (seed, step, chunk), the weighing by `sm`, each chunk's moments, x-y box and (when
   *  `mass` is not empty) mass, and its poses and parents in the lineage ring's slot. */
  void predictAndWeigh(const StepModel& sm, const hmcl::kernels::TPredictParams& pp, double shift,
                       LineageWindow::Node* ring,
                       std::vector<hmcl::kernels::TMoments>& chunkMoments,
                       std::vector<std::array<double, 4>>& chunkBox, std::vector<TChunkMass>& mass);
  /** The step's statistics from its chunks' moments and boxes, merged in chunk order into
   *  `m`: m_stats (ESS, the weights' variance, the weighted mean and spreads), the cloud's
   *  box, the extrema, the reference point moved to the mean. Returns the most likely
   *  particle. */
  std::size_t mergeStepStats(const std::vector<hmcl::kernels::TMoments>& chunkMoments,
                             const std::vector<std::array<double, 4>>& chunkBox,
                             hmcl::kernels::TMoments& m);
};

}  // namespace hmcl::pf
