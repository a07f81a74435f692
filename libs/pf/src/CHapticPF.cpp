// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/pf/CHapticPF.h>
#include <mrpt/math/distributions.h>
#include <mrpt/math/wrap2pi.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/poses/Lie/SE.h>
#include <mrpt/poses/Lie/SO.h>
#include <mrpt/poses/SO_SE_average.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace hmcl::pf
{
void TRecoveryOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                          const std::string& s)
{
  using hmcl::common::readDoubleInRange;
  hmcl::common::checkKnownKeys(
      c, s,
      {"enabled", "alpha_slow", "alpha_fast", "surprise", "margin", "max_share", "uniform_share",
       "candidates", "warmup", "region", "particles", "accept", "hold", "reject", "min_steps",
       "max_steps", "local_share", "local_xy", "local_yaw_deg"});
  const std::string where = "file " + hmcl::common::configFileName(c) + ", section [" + s + "]";
  enabled = c.read_bool(s, "enabled", enabled);
  alpha_slow = readDoubleInRange(c, s, "alpha_slow", alpha_slow, 0.0, 1.0);
  alpha_fast = readDoubleInRange(c, s, "alpha_fast", alpha_fast, 0.0, 1.0);
  if (alpha_fast < alpha_slow)
    throw std::runtime_error(where + ": alpha_fast must be >= alpha_slow");
  surprise = readDoubleInRange(c, s, "surprise", surprise, 0.0, 1e3);
  margin = readDoubleInRange(c, s, "margin", margin, 0.0, 1.0);
  max_share = readDoubleInRange(c, s, "max_share", max_share, 1e-6, 1 - 1e-6);
  uniform_share = readDoubleInRange(c, s, "uniform_share", uniform_share, 0.0, 1.0);
  candidates = int(readDoubleInRange(c, s, "candidates", candidates, 1, 1000));
  warmup = int(readDoubleInRange(c, s, "warmup", warmup, 0, 1e9));
  particles = std::size_t(readDoubleInRange(c, s, "particles", double(particles), 1, 1e8));
  accept = readDoubleInRange(c, s, "accept", accept, 0.0, 1e6);
  hold = int(readDoubleInRange(c, s, "hold", hold, 1, 1e9));
  reject = readDoubleInRange(c, s, "reject", reject, 0.0, 1e6);
  local_share = readDoubleInRange(c, s, "local_share", local_share, 0.0, 1.0);
  local_xy = readDoubleInRange(c, s, "local_xy", local_xy, 0.0, 1e3);
  local_yaw_deg = readDoubleInRange(c, s, "local_yaw_deg", local_yaw_deg, 0.0, 360.0);
  min_steps = int(readDoubleInRange(c, s, "min_steps", min_steps, 1, 1e9));
  max_steps = int(readDoubleInRange(c, s, "max_steps", max_steps, 1, 1e9));
  if (max_steps < min_steps) throw std::runtime_error(where + ": max_steps must be >= min_steps");
  region = readRegion(c, s, "region", region);
}

void TRecoveryOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  enabled       = " << (enabled ? "true" : "false") << "\n";
  if (!enabled) return;
  o << "  alpha_slow    = " << alpha_slow << ", alpha_fast = " << alpha_fast << " per step\n"
    << "  surprise      = " << surprise << " spreads of l_k below its mean\n"
    << "  margin        = " << margin << " of the short-term share over the long-term one\n"
    << "  max_share     = " << max_share
    << " (the rival's prior), uniform_share = " << uniform_share
    << "\n  local_share   = " << local_share << " drawn around the tracked particles (" << local_xy
    << " m, " << local_yaw_deg << " deg)"
    << "\n  candidates    = " << candidates << " per injected particle, warmup = " << warmup
    << " steps\n  accept        = " << accept << " nats held " << hold
    << " steps, reject = " << reject << " nats, min_steps = " << min_steps
    << ", max_steps = " << max_steps << " (the rival's sequential test)\n  region        = ";
  if (region)
    o << "[" << region->x0 << ", " << region->x1 << "] x [" << region->y0 << ", " << region->y1
      << "] m\n";
  else
    o << "the maps' extent\n";
}

std::optional<hmcl::maps::TPoseRegion> readRegion(const mrpt::config::CConfigFileBase& c,
                                                  const std::string& s, const std::string& key,
                                                  const std::optional<hmcl::maps::TPoseRegion>& def)
{
  const std::string v = c.read_string(s, key, "");
  if (v.empty()) return def;
  const std::vector<double> r = hmcl::common::parseNumberList(v).value_or(std::vector<double>{});
  if (r.size() != 4 || !(r[0] < r[1] && r[2] < r[3]))
    throw std::runtime_error("file " + hmcl::common::configFileName(c) + ", section [" + s +
                             "], key '" + key +
                             "': expected xmin,xmax,ymin,ymax with xmin < xmax " +
                             "and ymin < ymax [m], got '" + v + "'");
  return hmcl::maps::TPoseRegion{r[0], r[1], r[2], r[3]};
}

namespace
{
/** w[0] + w[1] + ... in index order (the same sum wherever it is taken). */
double sumInOrder(std::size_t n, const double* w)
{
  double acc = 0;
  for (std::size_t i = 0; i < n; ++i) acc += w[i];
  return acc;
}

/** w = exp(logw - maxLogW) (n of them) and their sum in index order: a chunk's mass, as the
 *  step's weighting pass computes it (its moments' weights, summed). */
double chunkSum(std::size_t n, const double* logw, double maxLogW, double* w)
{
  hmcl::kernels::expWeights(n, logw, maxLogW, w);
  return sumInOrder(n, w);
}

/** The seed of chunk c's stream at step k (splitmix64 of the three). */
uint32_t streamSeed(uint32_t seed, uint32_t step, uint32_t chunk)
{
  return uint32_t(hmcl::kernels::mix64((uint64_t(seed) << 32 | step) * 0x9E3779B97F4A7C15ull +
                                       chunk * 0xBF58476D1CE4E5B9ull));
}

void sampleTangent(mrpt::random::CRandomGenerator& rng, const Eigen::Matrix<double, 6, 6>& L,
                   mrpt::poses::Lie::SE<3>::tangent_vector& eps)
{
  double z[6];
  for (double& v : z) v = rng.drawGaussian1D_normalized();
  for (int i = 0; i < 6; ++i)
  {
    double s = 0;
    for (int j = 0; j <= i; ++j) s += L(i, j) * z[j];
    eps[i] = s;
  }
}
}  // namespace

// --- the particle arrays ---------------------------------------------------------------
void CHapticPF::prepare(std::size_t N)
{
  resize(N);
  if (lineageLag > 0)
  {
    // steps kept: lag + 1, or what fits in the budget beside the slot being written
    const std::size_t fit = lineageBudgetBytes / (N * sizeof(LineageWindow::Node));
    m_window.reset(std::min<std::size_t>(lineageLag + 1, std::max<std::size_t>(2, fit) - 1), N);
  }
}

void CHapticPF::resize(std::size_t n)
{
  for (auto& f : m_f) f.resize(n);
  applyShift();
  for (auto& f : m_P) f.resize(n);
  m_logw.resize(n);
  m_extremaValid = false;
  m_lin.resize(n);
}

mrpt::poses::CPose3D CHapticPF::pose(std::size_t i) const
{
  return mrpt::poses::CPose3D(
      mrpt::math::CQuaternionDouble(m_f[3][i], m_f[4][i], m_f[5][i], m_f[6][i]), m_f[0][i],
      m_f[1][i], m_f[2][i]);
}

Eigen::Matrix3d CHapticPF::verticalCov(std::size_t i) const
{
  Eigen::Matrix3d P;
  P << m_P[0][i], m_P[1][i], m_P[2][i], m_P[1][i], m_P[3][i], m_P[4][i], m_P[2][i], m_P[4][i],
      m_P[5][i];
  return P;
}

void CHapticPF::setParticle(std::size_t i, const mrpt::poses::CPose3D& p, double logw,
                            const Eigen::Matrix3d& V)
{
  const Eigen::Quaterniond q(p.getRotationMatrix().asEigen());
  const double v[kFields] = {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()};
  for (int k = 0; k < kFields; ++k) m_f[k][i] = v[k];
  const double pv[6] = {V(0, 0), V(0, 1), V(0, 2), V(1, 1), V(1, 2), V(2, 2)};
  for (int k = 0; k < 6; ++k) m_P[k][i] = float(pv[k]);
  applyShift();
  m_logw[i] = logw;
  m_essValid = m_extremaValid = false;
  m_boxValid = false;
  m_logMass = std::numeric_limits<double>::quiet_NaN();  // recomputed by the next step
}

void CHapticPF::resetGaussian(const mrpt::poses::CPose3D& mean,
                              const mrpt::math::CMatrixDouble66& covTangent, std::size_t N)
{
  if (N == 0) throw std::invalid_argument("CHapticPF: particle count must be > 0");
  Eigen::Matrix<double, 6, 6> C0 = covTangent.asEigen();
  m_V0.setZero();
  if (marginalizes(hmcl::maps::mapSet(map)))
  {
    // z, rx, ry are carried as a Gaussian per particle instead of being sampled.
    m_V0.diagonal() << std::max(C0(2, 2), 1e-12), std::max(C0(3, 3), 1e-14),
        std::max(C0(4, 4), 1e-14);
    dropVertical(C0);
  }
  const Eigen::Matrix<double, 6, 6> L = C0.isZero(0.0) ? C0 : choleskyL(C0);
  prepare(N);
  mrpt::poses::Lie::SE<3>::tangent_vector eps;
  for (std::size_t i = 0; i < N; ++i)
  {
    sampleTangent(m_rng, L, eps);
    // Position noise in the world frame; rotation noise on the right (body frame).
    const mrpt::poses::CPose3D d = mrpt::poses::Lie::SE<3>::exp(eps);
    mrpt::poses::CPose3D x = mean;
    x.setRotationMatrix(mrpt::math::CMatrixDouble33(
        (mean.getRotationMatrix().asEigen() * d.getRotationMatrix().asEigen()).eval()));
    x.x(mean.x() + eps[0]);
    x.y(mean.y() + eps[1]);
    x.z(mean.z() + eps[2]);
    setParticle(i, x, 0.0, m_V0);
  }
  restart(mean);
}

void CHapticPF::restart(const mrpt::poses::CPose3D& mean)
{
  const std::size_t N = m_logw.size();
  m_rival.reset();  // a rival of the particles before the start has nothing to test against
  m_step = 0;
  m_resampled = false;
  m_lineage.clear();
  const hmcl::kernels::TPoseSoA s{m_f[0].data(), m_f[1].data(), m_f[2].data(), m_f[3].data(),
                                  m_f[4].data(), m_f[5].data(), m_f[6].data()};
  if (lineageLag == 0)
  {
    m_lineage.reserve(4 * N);
    for (std::size_t i = 0; i < N; ++i) m_lin[i] = m_lineage.add(pose(i), 0u, LineageStore::kNone);
  }
  else
  {
    // step 0: every particle its own parent
    for (std::size_t i = 0; i < N; ++i) m_lin[i] = LineageStore::Id(i);
    hmcl::kernels::packPoses(N, s, m_lin.data(), 0, m_window.open(N));
    m_window.commit(0, true);
  }
  m_ref[0] = mean.x(), m_ref[1] = mean.y(), m_ref[2] = mean.z();
  m_stats = TParticleStats();
  m_stats.mean = mean;
  m_stats.ess = 1;
  m_boxValid = false;
  m_logMass = std::log(double(N));
  m_fit = TFitStats();
  m_lost.reset();
  m_burst = false;
  m_baseCount = kld ? std::max<std::size_t>(1, kld->KLD_minSampleSize) : N;
}

double CHapticPF::normalizeWeights(double* out_max_log_w)
{
  if (m_logw.empty()) return 0;
  double mx, mn;
  if (m_extremaValid && m_shift == 0)
  {
    // after a step: its weighting pass found the extrema; the shift is applied next step
    mx = m_maxLogW, mn = m_minLogW;
    m_shift = -mx;
    m_extremaValid = false;
  }
  else
  {
    applyShift();
    mx = hmcl::kernels::normalizeLogWeights(m_logw.size(), m_logw.data(), &mn);
  }
  m_logMass -= mx;
  if (out_max_log_w) *out_max_log_w = mx;
  return std::exp(mx - mn);  // as MRPT's: the ratio of the largest to the smallest weight
}

void CHapticPF::applyShift()
{
  if (m_shift == 0) return;
  const double s = m_shift;
  for (double& l : m_logw) l += s;  // l + (-max) == l - max: as if normalized in place
  m_shift = 0;
}

double CHapticPF::ESS() const
{
  if (m_essValid) return m_ess;
  if (m_logw.empty()) return 0;
  const double mx = *std::max_element(m_logw.begin(), m_logw.end());
  double s = 0, s2 = 0;
  for (double l : m_logw)
  {
    const double w = std::exp(l - mx);
    s += w, s2 += w * w;
  }
  return s * s / (s2 * double(m_logw.size()));
}

void CHapticPF::performSubstitution(const std::vector<size_t>& indx)
{
  // The new set is the old particles at `indx` (sorted, as MRPT's does), gathered into the
  // second set of arrays, which then becomes the first: nothing is allocated once warm.
  const std::vector<size_t>* idx = &indx;
  std::vector<size_t> sorted;
  if (!std::is_sorted(indx.begin(), indx.end()))
  {
    sorted = indx;
    std::sort(sorted.begin(), sorted.end());
    idx = &sorted;
  }
  const std::size_t n = idx->size();
  for (auto& f : m_swap) f.resize(n);
  for (auto& f : m_Pswap) f.resize(n);
  m_linSwap.resize(n);
  const long nl = long(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (long i = 0; i < nl; ++i)
  {
    const std::size_t j = (*idx)[std::size_t(i)];
    for (int k = 0; k < kFields; ++k) m_swap[k][std::size_t(i)] = m_f[k][j];
    for (int k = 0; k < 6; ++k) m_Pswap[k][std::size_t(i)] = m_P[k][j];
    m_linSwap[std::size_t(i)] = m_lin[j];
  }
  for (int k = 0; k < kFields; ++k) m_f[k].swap(m_swap[k]);
  for (int k = 0; k < 6; ++k) m_P[k].swap(m_Pswap[k]);
  m_lin.swap(m_linSwap);
  m_logw.assign(n, 0.0);
  m_logMass = std::log(double(n));
  m_shift = 0;
  // equal weights: their extrema and ESS are known
  m_maxLogW = m_minLogW = 0;
  m_extremaValid = n > 0;
  m_ess = 1;
  m_essValid = true;
  m_resampled = true;
}

double CHapticPF::observationLogLikelihood(const mrpt::obs::CSensoryFrame& sf,
                                           const mrpt::poses::CPose3D& pose) const
{
  if (!map) return 0;
  double l = 0;
  for (const auto& o : sf)
    if (o) l += map->computeObservationLikelihood(*o, pose);
  return l;
}

// --- one step's observation model --------------------------------------------------------
/** What weighs poses in a step: the vertical update and the (map, observation) pairs, chosen
 *  once per step; weigh() is what the chunk loop does after the prediction, for any poses. */
struct CHapticPF::StepModel
{
  struct Pair
  {
    const mrpt::maps::CMetricMap* map;
    std::unique_ptr<const hmcl::maps::IBatchLikelihood::Batch> batch;  ///< or pose by pose
    const mrpt::obs::CObservation* obs;
  };
  hmcl::maps::TMapSet maps;
  const mrpt::obs::CSensoryFrame* sf = nullptr;
  bool marginal = false;  ///< z, roll, pitch marginalized
  bool vertical = false;  ///< ... and updated by an observation this step
  hmcl::kernels::TVerticalParams vp;
  std::shared_ptr<const void> hold;  ///< keeps vp.grid alive
  std::vector<Pair> pairs;
  double pw = 1;
  std::optional<hmcl::maps::TPoseRegion> region;

  /** logw[i] += the step's log-likelihood of pose i (P: its vertical covariance, updated);
   *  `lik`: n doubles of scratch. */
  void weigh(const hmcl::kernels::TPoseSoA& s, float* const P[6], double* logw, std::size_t n,
             double* lik) const
  {
    if (vertical)
      hmcl::kernels::verticalUpdate(vp, n, s, P, logw);
    else if (marginal)
      hmcl::kernels::addVerticalNoise(vp.Q, n, P);
    if (pairs.empty()) return;
    hmcl::kernels::TPoseBatch b;
    b.n = n, b.x = s.x, b.y = s.y, b.z = s.z;
    b.qw = s.qw, b.qx = s.qx, b.qy = s.qy, b.qz = s.qz;
    // with powFactor 1 (the default) the likelihoods go straight into logw
    double* const acc = pw == 1 ? logw : lik;
    if (pw != 1) std::fill(lik, lik + n, 0.0);
    for (const auto& pr : pairs)
      if (pr.batch)
        pr.batch->addLogLikelihood(b, acc);
      else
        for (std::size_t i = 0; i < n; ++i)
          acc[i] += pr.map->computeObservationLikelihood(
              *pr.obs, mrpt::poses::CPose3D(
                           mrpt::math::CQuaternionDouble(s.qw[i], s.qx[i], s.qy[i], s.qz[i]),
                           s.x[i], s.y[i], s.z[i]));
    if (pw != 1)
      for (std::size_t i = 0; i < n; ++i) logw[i] += pw * lik[i];
  }
  bool weighsAnything() const { return vertical || !pairs.empty(); }

  /** Prepares the weighing of poses in `region` (everywhere without one) by the frame's
   *  observations: the vertical update by the first observation the floor map weighs in
   *  closed form (with the vertical noise Q), and the (map, observation) pairs the maps can
   *  weigh (the others add exactly 0), minus the one the vertical update weighs. Needs maps,
   *  sf, marginal and pw set. */
  void prepare(const double Q[3])
  {
    const hmcl::maps::TPoseRegion* const r = region ? &*region : nullptr;
    const mrpt::obs::CObservation* verticalObs = nullptr;
    vertical = false;
    hold.reset();
    pairs.clear();
    if (marginal && sf)
      for (const auto& o : *sf)
        if (o)
          if (auto v = maps.vertical->prepareVertical(*o, r))
          {
            vp = v->params;
            hold = std::move(v->hold);
            verticalObs = o.get();
            break;
          }
    vertical = verticalObs != nullptr;
    for (int k = 0; k < 3; ++k) vp.Q[k] = Q[k];
    vp.pw = pw;
    if (sf)
      for (const auto& e : maps.maps)
        for (const auto& o : *sf)
          if (o && e.map->canComputeObservationLikelihood(*o) &&
              !(e.map == maps.verticalMap && o.get() == verticalObs))
            pairs.push_back({e.map,
                             e.batch
                                 ? (r ? e.batch->prepareBatchIn(*o, *r) : e.batch->prepareBatch(*o))
                                 : nullptr,
                             o.get()});
  }
};

bool CHapticPF::marginalizes(const hmcl::maps::TMapSet& maps) const
{
  // marginalizing needs a floor map to update the vertical components with; without one
  // they are sampled like the others
  return maps.vertical && motion.vertical == TMotionModelOptions::VerticalModel::Marginalized;
}

void CHapticPF::growRegion(const hmcl::kernels::TPredictParams& pp, StepModel& sm)
{
  // The region where every predicted base falls: the cloud's box grown by the increment and
  // the largest translation noise (the normals are truncated at 5.77 sigma:
  // hmcl::kernels::drawNormals). A tiled map weighs the cloud in a dense window of it.
  if (!m_f[0].empty())
  {
    if (!m_boxValid)
    {
      hmcl::kernels::range(m_f[0].size(), m_f[0].data(), m_box[0], m_box[1]);
      hmcl::kernels::range(m_f[1].size(), m_f[1].data(), m_box[2], m_box[3]);
    }
    double noise = 0;
    for (int a = 0; a < pp.ndims; ++a)
      if (pp.dims[a] < 3)
        for (int b = 0; b <= a; ++b) noise += 5.77 * std::abs(pp.L[a][b]);
    const double grow =
        std::sqrt(pp.td[0] * pp.td[0] + pp.td[1] * pp.td[1] + pp.td[2] * pp.td[2]) + noise;
    sm.region =
        hmcl::maps::TPoseRegion{m_box[0] - grow, m_box[1] + grow, m_box[2] - grow, m_box[3] + grow};
  }
}

void CHapticPF::predictAndWeigh(const StepModel& sm, const hmcl::kernels::TPredictParams& pp,
                                double shift, LineageWindow::Node* ring,
                                std::vector<hmcl::kernels::TMoments>& chunkMoments,
                                std::vector<std::array<double, 4>>& chunkBox,
                                std::vector<TChunkMass>& mass)
{
  const std::size_t N = m_logw.size();
  const bool wantMass = !mass.empty();
  const long nc = long(chunkMoments.size());
#pragma omp parallel num_threads(threads)
  {
    hmcl::kernels::AlignedVector<float> normals(6 * kChunk);
    hmcl::kernels::AlignedVector<double> lik(kChunk), w(kChunk);
    // guided: contiguous runs of chunks (halving), so that a thread whose core the machine
    // gives less time takes fewer (static halves waited for it; chunk by chunk, as dynamic
    // hands them out, was slower: neighbouring chunks on different cores)
#pragma omp for schedule(guided)
    for (long cl = 0; cl < nc; ++cl)
    {
      const std::size_t c = std::size_t(cl), off = c * kChunk, n = std::min(N - off, kChunk);
      const hmcl::kernels::TPoseSoA s{m_f[0].data() + off, m_f[1].data() + off, m_f[2].data() + off,
                                      m_f[3].data() + off, m_f[4].data() + off, m_f[5].data() + off,
                                      m_f[6].data() + off};
      double* logw = m_logw.data() + off;
      // the last normalization's shift, applied here (l + (-max): exactly l - max)
      if (shift != 0)
        for (std::size_t i = 0; i < n; ++i) logw[i] += shift;
      if (pp.ndims > 0)
      {
        // one stream per (seed, step, chunk) (the 32-bit seed placed as it was for
        // cv::RNG's state; drawNormals mixes it again per lane, the draws depend on it)
        hmcl::kernels::drawNormals(
            uint64_t(streamSeed(m_seed, m_step, uint32_t(c))) << 32 | 0x5eedu,
            std::size_t(pp.ndims) * n, normals.data());
      }
      hmcl::kernels::predict(pp, normals.data(), n, s);
      auto& bx = chunkBox[c];
      hmcl::kernels::range(n, s.x, bx[0], bx[1]);
      hmcl::kernels::range(n, s.y, bx[2], bx[3]);
      float* const P[6] = {m_P[0].data() + off, m_P[1].data() + off, m_P[2].data() + off,
                           m_P[3].data() + off, m_P[4].data() + off, m_P[5].data() + off};
      sm.weigh(s, P, logw, n, lik.data());
      chunkMoments[c] = hmcl::kernels::moments(n, logw, s, m_ref, w.data());
      // (w: exp(logw - the chunk's largest), as chunkSum computes it)
      if (wantMass) mass[c] = {chunkMoments[c].maxLogW, sumInOrder(n, w.data())};
      if (ring) hmcl::kernels::packPoses(n, s, m_lin.data() + off, uint32_t(off), ring + off);
    }
  }
}

std::size_t CHapticPF::mergeStepStats(const std::vector<hmcl::kernels::TMoments>& chunkMoments,
                                      const std::vector<std::array<double, 4>>& chunkBox,
                                      hmcl::kernels::TMoments& m)
{
  // merged in chunk order: the same sums on any thread count
  const std::size_t N = m_logw.size(), nChunks = chunkMoments.size();
  std::size_t best = 0;
  for (std::size_t c = 0; c < nChunks; ++c)
  {
    m.merge(chunkMoments[c]);
    const std::size_t b = c * kChunk + chunkMoments[c].best;
    if (m_logw[b] > m_logw[best]) best = b;
    const auto& bx = chunkBox[c];
    if (c == 0)
      std::copy(bx.begin(), bx.end(), m_box);
    else
      m_box[0] = std::min(m_box[0], bx[0]), m_box[1] = std::max(m_box[1], bx[1]),
      m_box[2] = std::min(m_box[2], bx[2]), m_box[3] = std::max(m_box[3], bx[3]);
  }
  m_boxValid = N > 0;
  TParticleStats& st = m_stats;
  st.best = best;
  const double dN = double(N);
  st.ess = m.sw2 > 0 ? m.sw * m.sw / (m.sw2 * dN) : 0.0;
  st.weightsVariance = N > 1 ? (m.sw2 - m.sw * m.sw / dN) / (dN - 1) : 0.0;
  if (m.sw > 0)
  {
    const double mx = m.sx / m.sw, my = m.sy / m.sw, mz = m.sz / m.sw;
    st.var_x = std::max(0.0, m.sxx / m.sw - mx * mx);
    st.var_y = std::max(0.0, m.syy / m.sw - my * my);
    st.var_z = std::max(0.0, m.szz / m.sw - mz * mz);
    mrpt::math::CMatrixDouble33 Rm;
    for (int k = 0; k < 9; ++k) Rm(k / 3, k % 3) = m.sR[k] / m.sw;
    mrpt::poses::SO_average<3> ravg;
    ravg.append(Rm);
    const double t[3] = {m_ref[0] + mx, m_ref[1] + my, m_ref[2] + mz};
    st.mean = mrpt::poses::CPose3D(ravg.get_average(),
                                   mrpt::math::CVectorFixedDouble<3>({t[0], t[1], t[2]}));
    const double rbar = std::min(1.0, std::hypot(m.scos, m.ssin) / m.sw);
    st.std_yaw = rbar > 0 ? std::sqrt(-2.0 * std::log(rbar)) : M_PI;
    m_ref[0] = t[0], m_ref[1] = t[1], m_ref[2] = t[2];
  }
  m_ess = st.ess;
  m_essValid = true;
  m_maxLogW = m.maxLogW, m_minLogW = m.minLogW;
  m_extremaValid = N > 0;
  return best;
}

void CHapticPF::prediction_and_update_pfStandardProposal(
    const mrpt::obs::CActionCollection* action, const mrpt::obs::CSensoryFrame* observation,
    const mrpt::bayes::CParticleFilter::TParticleFilterOptions& PF_options)
{
  ++m_step;
  if (std::isnan(m_logMass) && !m_logw.empty())
  {
    // the prior's mass after weights were set from outside
    const double mx = *std::max_element(m_logw.begin(), m_logw.end());
    double sum = 0;
    for (double l : m_logw) sum += std::exp(l - mx);
    m_logMass = mx + m_shift + std::log(sum);
  }
  // every particle its own parent in this step's ring slot unless the last step resampled
  // (the substitution is the only thing that reorders m_lin)
  const bool ownParents = !m_resampled;
  m_resampled = false;
  m_essValid = m_extremaValid = false;
  // --- the odometry increment and its noise, the step's weighing -------------------------
  StepModel sm;
  sm.maps = hmcl::maps::mapSet(map);
  sm.sf = observation;
  sm.marginal = marginalizes(sm.maps);
  sm.pw = PF_options.powFactor;
  const TStepMotion mo = stepMotion(action, motion, sm.marginal);
  const hmcl::kernels::TPredictParams& pp = mo.pp;
  growRegion(pp, sm);
  sm.prepare(mo.Q);

  // --- the per-particle work, in chunks of kChunk particles: each chunk draws from its own
  // stream, seeded by (seed, step, chunk), and its statistics are merged in chunk order, so
  // the result does not depend on how the chunks are spread over threads. ----------------
  const std::size_t N = m_logw.size();
  const std::size_t nChunks = (N + kChunk - 1) / kChunk;
  const double shift = m_shift;
  m_shift = 0;  // folded into m_logw by the chunks below
  std::vector<hmcl::kernels::TMoments> chunkMoments(nChunks);
  std::vector<std::array<double, 4>> chunkBox(nChunks);
  // the chunks' masses, for a resampling at the step's end (KLD, a burst)
  const bool wantMass = kld || m_burst || recovery.enabled || m_ownResampling;
  std::vector<TChunkMass> mass(wantMass ? nChunks : 0);
  // the ring's slot for this step: each chunk writes its poses and parents there once done
  // with them (still in cache), and the slot is committed after the statistics
  LineageWindow::Node* const ring = lineageLag > 0 ? m_window.open(N) : nullptr;
  static_assert(sizeof(LineageWindow::Node) == 32 && sizeof(LineageStore::Id) == 4);
  predictAndWeigh(sm, pp, shift, ring, chunkMoments, chunkBox, mass);
  // --- the step's statistics, merged in chunk order ----------------------------------------
  hmcl::kernels::TMoments m;
  const std::size_t best = mergeStepStats(chunkMoments, chunkBox, m);
  // --- how well the step's observations fit the cloud: l_k = log sum_i w_i p(z | x_i) over
  // the normalized prior weights ------------------------------------------------------------
  const double logMass = N > 0 && m.sw > 0 ? m.maxLogW + std::log(m.sw) : -HUGE_VAL;
  m_fit.burst = m_fit.adopted = m_fit.dropped = false;
  m_fit.injected = 0;
  if (sm.weighsAnything() && N > 0)
  {
    m_fit.logLik = logMass - m_logMass;
    const double l = std::max(m_fit.logLik, -1e6);  // a cloud off every map: finite
    m_fit.mean = m_lost.mean(), m_fit.sd = m_lost.sd();
    m_fit.surprising = m_lost.update(l, recovery);
    if (recovery.enabled && !m_burst && !m_rival && (m_lost.lost(recovery) || m_forceBurst))
    {
      m_fit.burst = true;  // and the detector settles: another burst waits for new misfits
      m_lost.settle();
    }
  }
  else
  {
    m_fit.logLik = std::numeric_limits<double>::quiet_NaN();
    m_fit.surprising = false;
  }
  m_logMass = logMass;
  m_forceBurst = false;
  if (ring)
    m_window.commit(best, ownParents);
  else
    extendLineage();
  const LineageStore::Id bestLin = N > 0 ? m_lin[best] : LineageStore::kNone;
  if (kld || m_burst || m_ownResampling) resampleAtEnd(PF_options.BETA, wantMass ? &mass : nullptr);
  if (m_burst && m_logw.size() <= m_baseCount) m_burst = false;
  if (m_rival) testRival(action, observation, PF_options, bestLin);
  if (m_fit.burst) spawnRival(sm);
  m_fit.slow = m_lost.slow(), m_fit.fast = m_lost.fast();
  m_fit.rival = m_rival ? m_rival->size() : 0;
  m_fit.rivalLogOdds = m_rival ? m_rivalTest.logOdds() : 0;
}

// --- KLD-sampling, the systematic draw and injection -------------------------------------
const std::vector<std::size_t>& CHapticPF::systematic(std::size_t n, double u0,
                                                      const std::vector<TChunkMass>* mass)
{
  // n evenly spaced draws (u0 in [0, 1)) over the linear weights' running sum, one pass over
  // the weights: each chunk's mass (its largest log-weight and the sum of exp(logw - that),
  // from the step's weighting pass when given) places its draws, then each chunk sums its
  // weights again in cache and sweeps its own draws
  const std::size_t N = m_logw.size();
  const std::size_t nc = (N + kChunk - 1) / kChunk;
  const long ncl = long(nc);
  if (!mass || mass->size() != nc)
  {
    m_mass.resize(nc);
#pragma omp parallel num_threads(threads)
    {
      hmcl::kernels::AlignedVector<double> w(kChunk);
#pragma omp for schedule(static)
      for (long c = 0; c < ncl; ++c)
      {
        const std::size_t i0 = std::size_t(c) * kChunk, e = std::min(N, i0 + kChunk);
        double mn, mx;
        hmcl::kernels::range(e - i0, m_logw.data() + i0, mn, mx);
        m_mass[std::size_t(c)] = {mx, chunkSum(e - i0, m_logw.data() + i0, mx, w.data())};
      }
    }
    mass = &m_mass;
  }
  const std::vector<TChunkMass>& cm = *mass;
  double G = -HUGE_VAL;
  for (const auto& c : cm) G = std::max(G, c.maxLogW);
  std::vector<double> part(nc + 1, 0.0), scale(nc);
  for (std::size_t c = 0; c < nc; ++c)
  {
    // a chunk without mass (every log-weight -inf) draws nothing
    const bool some = cm[c].maxLogW > -HUGE_VAL && std::isfinite(cm[c].sum);
    scale[c] = some ? std::exp(cm[c].maxLogW - G) : 0.0;
    part[c + 1] = part[c] + (some ? cm[c].sum * scale[c] : 0.0);
  }
  std::vector<std::size_t>& idx = m_idx;
  idx.resize(n);
  if (!(part[nc] > 0) || !std::isfinite(part[nc]))
  {
    // no particle has weight: evenly over all
    for (std::size_t k = 0; k < n; ++k)
      idx[k] = std::min(N - 1, std::size_t((double(k) + u0) * double(N) / double(n)));
    return idx;
  }
  const double step = part[nc] / double(n);
  // the first draw at or after P: draw k is at (k + u0) * step
  const auto firstDraw = [&](double P)
  {
    if (!(P > 0)) return std::size_t(0);
    double g = std::ceil(P / step - u0);
    std::size_t k = std::size_t(std::clamp(g, 0.0, double(n)));
    while (k > 0 && (double(k - 1) + u0) * step >= P) --k;
    while (k < n && (double(k) + u0) * step < P) ++k;
    return k;
  };
  const double istep = 1 / step;
#pragma omp parallel num_threads(threads)
  {
    hmcl::kernels::AlignedVector<double> w(kChunk), d(kChunk);
#pragma omp for schedule(static)
    for (long cl = 0; cl < ncl; ++cl)
    {
      const std::size_t c = std::size_t(cl);
      const std::size_t k0 = firstDraw(part[c]), k1 = c + 1 == nc ? n : firstDraw(part[c + 1]);
      if (k0 >= k1) continue;
      const std::size_t i0 = c * kChunk, m = std::min(N, i0 + kChunk) - i0;
      // the draws below each particle's running sum: D_i = ceil(cum_i / step - u0) within
      // [k0, k1] (the chunk's last particle takes what rounding leaves)
      hmcl::kernels::expWeights(m, m_logw.data() + i0, cm[c].maxLogW, w.data());
      const double sc = scale[c];
      double cum = part[c];
      for (std::size_t i = 0; i < m; ++i) d[i] = (cum += sc * w[i]);
      const double lo = double(k0), hi = double(k1);
      for (std::size_t i = 0; i < m; ++i) d[i] = std::clamp(std::ceil(d[i] * istep - u0), lo, hi);
      d[m - 1] = hi;
      // particle i takes draws [D_(i-1), D_i): stored without a branch per draw, each
      // particle writing slot D_(i-1) (the last writer of a slot is the particle whose
      // range starts there) and the further copies filled by a running maximum
      std::size_t* const out = idx.data();
      std::fill(out + k0, out + k1, i0);
      std::size_t prev = k0;
      for (std::size_t i = 0; i < m; ++i)
      {
        if (prev < k1) out[prev] = i0 + i;
        prev = std::size_t(d[i]);
      }
      for (std::size_t k = k0 + 1; k < k1; ++k) out[k] = std::max(out[k], out[k - 1]);
    }
  }
  return idx;
}

std::size_t CHapticPF::kldBins(const std::vector<std::size_t>& idx, const mrpt::slam::TKLDParams& k,
                               std::size_t enough)
{
  // the (x, y, yaw) bins of the particles drawn, over the cloud's box, counted in blocks of
  // draws until all are counted or there are `enough`: the bins of the particles a block
  // spans (idx is sorted) computed on the threads, then the drawn ones marked in a bitmap
  const std::size_t n = idx.size();
  if (n == 0) return 0;
  const double bxy = k.KLD_binSize_XY, bphi = k.KLD_binSize_PHI;
  double xr[2], yr[2];
  cloudBox(xr, yr);
  const int64_t lo[3] = {int64_t(std::floor(xr[0] / bxy)), int64_t(std::floor(yr[0] / bxy)),
                         int64_t(std::floor(-M_PI / bphi))};
  hmcl::kernels::TBinGrid g;
  g.x0 = double(lo[0]) * bxy, g.y0 = double(lo[1]) * bxy, g.z0 = double(lo[2]) * bphi;
  g.cxy = bxy, g.cyaw = bphi;
  g.nx = uint64_t(int64_t(std::floor(xr[1] / bxy)) - lo[0] + 1);
  g.ny = uint64_t(int64_t(std::floor(yr[1] / bxy)) - lo[1] + 1);
  g.nz = uint64_t(int64_t(std::floor(M_PI / bphi)) - lo[2] + 1);
  const uint64_t ncell = g.nx * g.ny * g.nz;
  const bool bitmap = ncell <= (uint64_t(1) << 30);
  std::vector<uint64_t> bits(bitmap ? std::size_t((ncell + 63) / 64) : 0, 0), sorted;
  // a block: at most kBlock draws of particles at most kSpan apart
  constexpr std::size_t kBlock = 65536, kSpan = 65536, kPart = 8192;
  m_binKey.resize(kSpan);
  double* const key = m_binKey.data();
  std::size_t count = 0;
  for (std::size_t b0 = 0, b1 = 0; b0 < n && count < enough; b0 = b1)
  {
    const std::size_t s0 = idx[b0];
    b1 =
        std::size_t(std::upper_bound(idx.begin() + long(b0),
                                     idx.begin() + long(std::min(n, b0 + kBlock)), s0 + kSpan - 1) -
                    idx.begin());
    const std::size_t span = idx[b1 - 1] + 1 - s0;
    // the span in parts of kPart, whatever the thread count
    const long parts = long((span + kPart - 1) / kPart);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long p = 0; p < parts; ++p)
    {
      const std::size_t o = std::size_t(p) * kPart, m = std::min(span - o, kPart), i0 = s0 + o;
      const hmcl::kernels::TPoseSoA ps{m_f[0].data() + i0, m_f[1].data() + i0, m_f[2].data() + i0,
                                       m_f[3].data() + i0, m_f[4].data() + i0, m_f[5].data() + i0,
                                       m_f[6].data() + i0};
      hmcl::kernels::binKeys(g, m, ps, key + o);
    }
    for (std::size_t j = b0; j < b1; ++j)
    {
      const std::size_t i = idx[j];
      if (j > b0 && i == idx[j - 1]) continue;  // a copy: the same bin
      const uint64_t c = uint64_t(key[i - s0]);
      if (bitmap)
      {
        uint64_t& w = bits[c >> 6];
        const uint64_t bit = uint64_t(1) << (c & 63);
        count += (w & bit) == 0;
        w |= bit;
      }
      else
        sorted.push_back(c);
    }
    if (!bitmap)
    {
      std::sort(sorted.begin(), sorted.end());
      sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
      count = sorted.size();
    }
  }
  return count;
}

std::size_t CHapticPF::kldBinsEnough(const mrpt::slam::TKLDParams& k)
{
  // the fewest bins whose KLD count reaches KLD_maxSampleSize (more change nothing), by
  // doubling then bisection over MRPT's bound
  const auto count = [&](std::size_t bins)
  {
    return bins > 1 ? std::round(0.5 / k.KLD_epsilon *
                                 mrpt::math::chi2inv(1 - k.KLD_delta, unsigned(bins - 1)))
                    : 0.0;
  };
  const double cap = double(std::max<unsigned>(1, k.KLD_maxSampleSize));
  std::size_t hi = 2;
  while (count(hi) < cap && hi < (std::size_t(1) << 40)) hi *= 2;
  std::size_t lo = hi / 2;
  while (lo + 1 < hi)
  {
    const std::size_t mid = lo + (hi - lo) / 2;
    (count(mid) >= cap ? hi : lo) = mid;
  }
  return hi;
}

double CHapticPF::largestLogW() const
{
  if (m_extremaValid) return m_maxLogW;
  double mn = 0, mx = 0;
  hmcl::kernels::range(m_logw.size(), m_logw.data(), mn, mx);
  return mx;
}

void CHapticPF::cloudBox(double x[2], double y[2]) const
{
  if (m_boxValid)
  {
    x[0] = m_box[0], x[1] = m_box[1], y[0] = m_box[2], y[1] = m_box[3];
    return;
  }
  hmcl::kernels::range(m_f[0].size(), m_f[0].data(), x[0], x[1]);
  hmcl::kernels::range(m_f[1].size(), m_f[1].data(), y[0], y[1]);
}

bool CHapticPF::resampleAtEnd(double beta, const std::vector<TChunkMass>* mass)
{
  const std::size_t N = m_logw.size();
  if (N == 0) return false;
  mrpt::random::CRandomGenerator rng(streamSeed(m_seed, m_step, 0xfffffffeu));
  const double u0 = rng.drawUniform(0.0, 1.0);
  bool resample = m_stats.ess < beta;
  // the count: KLD's (the configured one, or during a recovery burst MRPT's defaults from the
  // burst's size down to the count before it)
  mrpt::slam::TKLDParams burstKld;
  burstKld.KLD_minSampleSize = unsigned(m_baseCount);
  burstKld.KLD_maxSampleSize = unsigned(std::max<std::size_t>(m_baseCount, recovery.particles));
  const mrpt::slam::TKLDParams* k = kld ? &*kld : (m_burst ? &burstKld : nullptr);
  std::size_t target = N;
  const std::vector<std::size_t>* idx = nullptr;
  if (k)
  {
    idx = &systematic(N, u0, mass);
    const std::size_t bins = kldBins(*idx, *k, kldBinsEnough(*k));
    double nx = double(k->KLD_minSampleSize);
    if (bins > 1)
      nx = std::round(0.5 / k->KLD_epsilon *
                      mrpt::math::chi2inv(1 - k->KLD_delta, unsigned(bins - 1)));
    target = std::size_t(std::clamp(nx, double(std::max<unsigned>(1, k->KLD_minSampleSize)),
                                    double(std::max<unsigned>(1, k->KLD_maxSampleSize))));
    if (target < N / 2) resample = true;
  }
  if (!resample) return false;
  if (!idx || idx->size() != target) idx = &systematic(target, u0, mass);
  performSubstitution(*idx);
  return true;
}

namespace
{
/** The base height that puts the feet (base frame, level attitude) on the floor at (x, y,
 *  yaw): the mean over the feet whose floor is known, else the floor under the base, else
 *  `fallback`. */
double baseHeight(const hmcl::maps::IVerticalLikelihood* floor, const hmcl::kernels::TFeet* feet,
                  double x, double y, double yaw, double fallback)
{
  if (!floor) return fallback;
  const double c = std::cos(yaw), s = std::sin(yaw);
  double sum = 0, meanFootZ = 0;
  int n = 0;
  if (feet)
    for (int f = 0; f < feet->n; ++f)
    {
      const double* p = feet->p[f];
      meanFootZ += p[2] / feet->n;
      double h;
      if (floor->floorHeight(x + c * p[0] - s * p[1], y + s * p[0] + c * p[1], h))
        sum += h - p[2], ++n;
    }
  if (n > 0) return sum / n;
  double h;
  return floor->floorHeight(x, y, h) ? h - meanFootZ : fallback;
}

/** `want` systematic draws at offset u0 in [0, 1) from the linear weights exp(lw - max)
 *  (a non-finite lw weighs 0): indices in increasing order, spread evenly over all when no
 *  weight is positive. */
std::vector<std::size_t> systematicIndices(const double* lw, std::size_t n, std::size_t want,
                                           double u0)
{
  double mx = -HUGE_VAL;
  for (std::size_t i = 0; i < n; ++i) mx = std::max(mx, lw[i]);
  std::vector<double> cum(n);
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i)
    cum[i] = (sum += std::isfinite(lw[i]) ? std::exp(lw[i] - mx) : 0.0);
  std::vector<std::size_t> idx(want);
  std::size_t j = 0;
  for (std::size_t k = 0; k < want; ++k)
  {
    const double u = sum > 0 ? (double(k) + u0) * sum / double(want) : 0;
    while (sum > 0 && j + 1 < n && cum[j] <= u) ++j;
    idx[k] = sum > 0 ? j : std::min(n - 1, k * n / want);
  }
  return idx;
}
}  // namespace

void CHapticPF::inject(const StepModel& sm, std::size_t at, std::size_t n, const CHapticPF* around)
{
  hmcl::maps::TPoseRegion R = recovery.region ? *recovery.region : sm.maps.extent();
  if (R.x0 > R.x1) return;  // no map knows any place: the slots keep their survivors' copies
  // the proposals: each (sampler, observation) that proposes anything, the uniform one and,
  // with `around`, its particles widened (the tracked set's neighbourhood)
  struct Proposal
  {
    const hmcl::maps::IPoseSampler* sampler;  ///< nullptr: uniform over R, or around
    const mrpt::obs::CObservation* obs;
  };
  std::vector<Proposal> props;
  if (sm.sf)
    for (const auto& e : sm.maps.maps)
      if (e.sampler)
        for (const auto& o : *sm.sf)
          if (o && e.sampler->samplePoses(*o, R, 0, 0, nullptr, nullptr, nullptr, nullptr))
            props.push_back({e.sampler, o.get()});
  const std::size_t nLocal = around && around->size() > 0
                                 ? std::size_t(std::llround(recovery.local_share * double(n)))
                                 : 0;
  const std::size_t nUniform =
      props.empty() ? n - nLocal
                    : std::size_t(std::llround(recovery.uniform_share * double(n - nLocal)));
  const std::size_t nSampled = n - nLocal - nUniform;
  // the candidates are weighed by the step's observations over R, not over the cloud's region
  StepModel im;
  im.maps = sm.maps, im.sf = sm.sf, im.marginal = sm.marginal, im.pw = sm.pw;
  im.region = R;
  im.prepare(sm.vp.Q);
  const double rollPitch[2] = {m_stats.mean.pitch(), m_stats.mean.roll()};
  const hmcl::kernels::TFeet* feet = im.vertical ? &im.vp.feet : nullptr;
  const double zFallback = m_stats.mean.z();
  std::size_t written = at;
  const std::size_t nProps = props.size() + 2;
  for (std::size_t p = 0; p < nProps; ++p)
  {
    const bool uniform = p == props.size(), local = p == props.size() + 1;
    const std::size_t want = local ? nLocal
                             : uniform
                                 ? nUniform
                                 : nSampled / props.size() + (p < nSampled % props.size() ? 1 : 0);
    if (want == 0) continue;
    const std::size_t nc = want * std::size_t(std::max(1, recovery.candidates));
    const uint64_t seed = uint64_t(streamSeed(m_seed, m_step, 0xfffffff0u - uint32_t(p)));
    std::vector<double> x(nc), y(nc), yaw(nc), logq(nc);
    if (local)
    {
      around->drawAround(nc, seed, recovery.local_xy, mrpt::DEG2RAD(recovery.local_yaw_deg),
                         x.data(), y.data(), yaw.data(), logq.data());
      // a region given for the new particles holds them (q = infinity outside: not drawn)
      if (recovery.region)
        for (std::size_t i = 0; i < nc; ++i)
          if (!(x[i] >= R.x0 && x[i] <= R.x1 && y[i] >= R.y0 && y[i] <= R.y1)) logq[i] = HUGE_VAL;
    }
    else if (uniform)
    {
      mrpt::random::CRandomGenerator rng(uint32_t(hmcl::kernels::mix64(seed)));
      const double lq = -std::log((R.x1 - R.x0) * (R.y1 - R.y0) * 2 * M_PI);
      for (std::size_t i = 0; i < nc; ++i)
      {
        x[i] = rng.drawUniform(R.x0, R.x1), y[i] = rng.drawUniform(R.y0, R.y1);
        yaw[i] = rng.drawUniform(-M_PI, M_PI);
        logq[i] = lq;
      }
    }
    else
      props[p].sampler->samplePoses(*props[p].obs, R, nc, seed, x.data(), y.data(), yaw.data(),
                                    logq.data());
    // the candidates as particles, weighed by the step's observations
    std::vector<hmcl::kernels::AlignedVector<double>> f(kFields,
                                                        hmcl::kernels::AlignedVector<double>(nc));
    std::vector<hmcl::kernels::AlignedVector<float>> P(6, hmcl::kernels::AlignedVector<float>(nc));
    for (std::size_t i = 0; i < nc; ++i)
    {
      const double z =
          baseHeight(im.marginal ? im.maps.vertical : nullptr, feet, x[i], y[i], yaw[i], zFallback);
      const mrpt::poses::CPose3D pose(x[i], y[i], z + m_injectDz, yaw[i], rollPitch[0],
                                      rollPitch[1]);
      const Eigen::Quaterniond q(pose.getRotationMatrix().asEigen());
      const double v[kFields] = {pose.x(), pose.y(), pose.z(), q.w(), q.x(), q.y(), q.z()};
      for (int k = 0; k < kFields; ++k) f[std::size_t(k)][i] = v[k];
      const double pv[6] = {m_V0(0, 0), m_V0(0, 1), m_V0(0, 2), m_V0(1, 1), m_V0(1, 2), m_V0(2, 2)};
      for (int k = 0; k < 6; ++k) P[std::size_t(k)][i] = float(pv[k]);
    }
    std::vector<double> lw(nc, 0.0), scratch(nc);
    const hmcl::kernels::TPoseSoA s{f[0].data(), f[1].data(), f[2].data(), f[3].data(),
                                    f[4].data(), f[5].data(), f[6].data()};
    float* const Pp[6] = {P[0].data(), P[1].data(), P[2].data(),
                          P[3].data(), P[4].data(), P[5].data()};
    im.weigh(s, Pp, lw.data(), nc, scratch.data());
    // importance weights L / q, then `want` systematic draws
    for (std::size_t i = 0; i < nc; ++i) lw[i] -= logq[i];
    mrpt::random::CRandomGenerator rng(uint32_t(hmcl::kernels::mix64(seed + 1)));
    const auto idx = systematicIndices(lw.data(), nc, want, rng.drawUniform(0.0, 1.0));
    for (std::size_t k = 0; k < want && written < at + n; ++k, ++written)
    {
      const std::size_t src = idx[k];
      for (int q = 0; q < kFields; ++q) m_f[q][written] = f[std::size_t(q)][src];
      for (int q = 0; q < 6; ++q) m_P[q][written] = P[std::size_t(q)][src];
      m_logw[written] = 0;
    }
  }
}

void CHapticPF::drawAround(std::size_t nc, uint64_t seed, double sxy, double syaw, double* x,
                           double* y, double* yaw, double* logq) const
{
  // particles drawn by weight (systematic), each moved by N(0, sxy^2) in x and y and
  // N(0, syaw^2) in yaw: the proposal is the prior of this part of the burst (logq = 0)
  mrpt::random::CRandomGenerator rng(uint32_t(hmcl::kernels::mix64(seed)));
  const auto idx = systematicIndices(m_logw.data(), size(), nc, rng.drawUniform(0.0, 1.0));
  for (std::size_t k = 0; k < nc; ++k)
  {
    const std::size_t i = idx[k];
    const double qw = m_f[3][i], qx = m_f[4][i], qy = m_f[5][i], qz = m_f[6][i];
    x[k] = m_f[0][i] + sxy * rng.drawGaussian1D_normalized();
    y[k] = m_f[1][i] + sxy * rng.drawGaussian1D_normalized();
    yaw[k] = mrpt::math::wrapToPi(std::atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)) +
                                  syaw * rng.drawGaussian1D_normalized());
    logq[k] = 0;
  }
}

// --- the recovery burst's rival ----------------------------------------------------------
void CHapticPF::spawnRival(const StepModel& sm)
{
  auto r = std::make_unique<CHapticPF>();
  r->map = map;
  r->motion = motion;
  r->threads = threads;
  r->lineageLag = 1;  // its past is not kept: an adopted rival's is the tracked set's best
  r->recovery = recovery;
  r->recovery.enabled = false;
  r->m_ownResampling = true;
  // The rival differs from the tracked set only in where it puts the robot (x, y, yaw): its
  // particles start with the tracked set's attitude, height above the floor under the feet
  // and vertical covariance, so the test compares places, not a fresh vertical state with
  // a settled one.
  r->m_V0 = meanVerticalCov();
  r->m_stats = m_stats;
  if (sm.marginal && sm.maps.vertical && sm.vertical)
  {
    const auto& t = m_stats.mean;
    r->m_injectDz = t.z() - baseHeight(sm.maps.vertical, &sm.vp.feet, t.x(), t.y(), t.yaw(), t.z());
  }
  const std::size_t n = std::max(recovery.particles, size());
  r->prepare(n);
  r->m_seed = streamSeed(m_seed, m_step, 0xfffffffdu);
  r->inject(sm, 0, n, this);
  r->restart(m_stats.mean);
  r->m_burst = true;  // KLD shrinks it to the tracked count as its particles agree
  r->m_baseCount = std::max<std::size_t>(1, size());
  m_rival = std::move(r);
  m_rivalTest.start(recovery);
  m_fit.injected = n;
}

void CHapticPF::testRival(const mrpt::obs::CActionCollection* action,
                          const mrpt::obs::CSensoryFrame* observation,
                          const mrpt::bayes::CParticleFilter::TParticleFilterOptions& opts,
                          LineageStore::Id bestLin)
{
  // the rival's step, as mrpt::bayes::CParticleFilter::executeOn runs the tracked set's
  // (its resampling from its own stream: resampleAtEnd)
  m_rival->prediction_and_update_pfStandardProposal(action, observation, opts);
  m_rival->normalizeWeights();
  // the log Bayes factor of this step's observations: l_k under each predicted set
  const auto v = m_rivalTest.step(m_rival->m_fit.logLik, m_fit.logLik, recovery);
  if (v == RivalTest::Verdict::Adopt)
  {
    m_fit.adopted = true;
    adoptRival(bestLin);
  }
  else if (v == RivalTest::Verdict::Drop)
  {
    m_fit.dropped = true;
    m_rival.reset();
  }
  if (v != RivalTest::Verdict::Undecided) m_lost.settle();
}

void CHapticPF::adoptRival(LineageStore::Id bestLin)
{
  CHapticPF& r = *m_rival;
  r.applyShift();
  const std::size_t n = r.size();
  resize(n);
  for (int k = 0; k < kFields; ++k) m_f[k].swap(r.m_f[k]);
  for (int k = 0; k < 6; ++k) m_P[k].swap(r.m_P[k]);
  m_logw.swap(r.m_logw);
  m_shift = 0;
  // the rival's past is the tracked set's most likely particle's (as injected particles')
  std::fill(m_lin.begin(), m_lin.end(), bestLin);
  m_resampled = true;
  m_logMass = r.m_logMass;
  m_maxLogW = r.m_maxLogW, m_minLogW = r.m_minLogW, m_extremaValid = r.m_extremaValid;
  m_ess = r.m_ess, m_essValid = r.m_essValid;
  std::copy(r.m_box, r.m_box + 4, m_box);
  m_boxValid = r.m_boxValid;
  std::copy(r.m_ref, r.m_ref + 3, m_ref);
  m_stats = r.m_stats;
  m_burst = r.m_burst;
  m_baseCount = r.m_baseCount;
  m_rival.reset();
}

Eigen::Matrix3d CHapticPF::meanVerticalCov() const
{
  Eigen::Matrix3d V = m_V0;
  const std::size_t n = size();
  if (n == 0) return V;
  const double mx = largestLogW();
  double P[6] = {0, 0, 0, 0, 0, 0}, sw = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    const double w = std::exp(m_logw[i] - mx);
    sw += w;
    for (int k = 0; k < 6; ++k) P[k] += w * double(m_P[k][i]);
  }
  if (!(sw > 0)) return V;
  for (double& v : P) v /= sw;
  V << P[0], P[1], P[2], P[1], P[3], P[4], P[2], P[4], P[5];
  return V;
}

void CHapticPF::resetUniform(std::size_t N, const mrpt::obs::CSensoryFrame* first,
                             const mrpt::math::CMatrixDouble66& covTangent, double z,
                             const std::optional<hmcl::maps::TPoseRegion>& region)
{
  if (N == 0) throw std::invalid_argument("CHapticPF: particle count must be > 0");
  const auto maps = hmcl::maps::mapSet(map);
  const hmcl::maps::TPoseRegion R =
      region ? *region : (recovery.region ? *recovery.region : maps.extent());
  if (!(R.x0 < R.x1 && R.y0 < R.y1))
    throw std::runtime_error(
        "CHapticPF: a uniform start needs a region, or a map whose extent it takes");
  const Eigen::Matrix<double, 6, 6> C0 = covTangent.asEigen();
  // the feet of the first step, to put on the floor
  std::optional<hmcl::maps::IVerticalLikelihood::TVertical> v;
  if (maps.vertical && first)
    for (const auto& o : *first)
      if (o && (v = maps.vertical->prepareVertical(*o, nullptr))) break;
  const bool marginal = marginalizes(maps);
  m_V0.setZero();
  if (marginal)
    m_V0.diagonal() << std::max(C0(2, 2), 1e-12), std::max(C0(3, 3), 1e-14),
        std::max(C0(4, 4), 1e-14);
  prepare(N);
  for (std::size_t i = 0; i < N; ++i)
  {
    const double x = m_rng.drawUniform(R.x0, R.x1), y = m_rng.drawUniform(R.y0, R.y1);
    const double yaw = m_rng.drawUniform(-M_PI, M_PI);
    double h = baseHeight(maps.vertical, v ? &v->params.feet : nullptr, x, y, yaw, z);
    if (!marginal) h += std::sqrt(C0(2, 2)) * m_rng.drawGaussian1D_normalized();
    setParticle(i, mrpt::poses::CPose3D(x, y, h, yaw, 0, 0), 0.0, m_V0);
  }
  restart(mrpt::poses::CPose3D(0.5 * (R.x0 + R.x1), 0.5 * (R.y0 + R.y1), z, 0, 0, 0));
}

std::vector<mrpt::math::TPose3D> CHapticPF::trajectory(std::size_t i) const
{
  return lineageLag > 0 ? m_window.trace(m_lin[i]) : m_lineage.trace(m_lin[i]);
}

void CHapticPF::extendLineage()
{
  // the exact store (lineageLag = 0); the ring is written in the chunk loop
  const std::size_t N = m_logw.size();
  const LineageStore::Id first = m_lineage.grow(N);
  const long n = long(N);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (long il = 0; il < n; ++il)
  {
    const std::size_t i = std::size_t(il);
    const auto id = LineageStore::Id(first + LineageStore::Id(i));
    m_lineage.set(id, m_f[0][i], m_f[1][i], m_f[2][i], m_f[3][i], m_f[4][i], m_f[5][i], m_f[6][i],
                  m_step, m_lin[i]);
    m_lin[i] = id;
  }
  const auto limit = [&]()
  {
    const std::size_t kept = m_lineage.keptAtLastCollect();
    return kept + std::max(kept / 2, 4 * N);
  };
  if (m_lineage.size() > limit())
  {
    m_lineage.collect(m_lin.data(), N);
    // room for the steps until the next collection, and no more (no vector doubling)
    m_lineage.setCapacity(limit() + N);
  }
}

}  // namespace hmcl::pf
