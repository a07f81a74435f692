// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/pf/CHapticPF.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/poses/Lie/SE.h>
#include <mrpt/poses/Lie/SO.h>
#include <mrpt/poses/SO_SE_average.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hmcl::pf
{
namespace
{
using VerticalModel = TMotionModelOptions::VerticalModel;
const hmcl::common::TEnumName<VerticalModel> kVerticalNames[] = {
    {VerticalModel::Sampled, "sampled"}, {VerticalModel::Marginalized, "marginalized"}};
}  // namespace

void TMotionModelOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                             const std::string& s)
{
  using hmcl::common::readDoubleInRange;
  hmcl::common::checkKnownKeys(c, s,
                               {"cov_scale", "extra_std_xy", "extra_std_z", "extra_std_yaw_deg",
                                "extra_std_rollpitch_deg", "vertical"});
  cov_scale = readDoubleInRange(c, s, "cov_scale", cov_scale, 0.0, 1e6);
  extra_std_xy = readDoubleInRange(c, s, "extra_std_xy", extra_std_xy, 0.0, 10.0);
  extra_std_z = readDoubleInRange(c, s, "extra_std_z", extra_std_z, 0.0, 10.0);
  extra_std_yaw_deg = readDoubleInRange(c, s, "extra_std_yaw_deg", extra_std_yaw_deg, 0.0, 180.0);
  extra_std_rollpitch_deg =
      readDoubleInRange(c, s, "extra_std_rollpitch_deg", extra_std_rollpitch_deg, 0.0, 180.0);
  vertical = hmcl::common::enumValue(
      c.read_string(s, "vertical", enumName(vertical, kVerticalNames)), kVerticalNames, "vertical",
      "file " + hmcl::common::configFileName(c) + ", section [" + s + "]");
}

void TMotionModelOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  cov_scale               = " << cov_scale << "\n"
    << "  extra_std_xy            = " << extra_std_xy << " m/step\n"
    << "  extra_std_z             = " << extra_std_z << " m/step\n"
    << "  extra_std_yaw_deg       = " << extra_std_yaw_deg << " deg/step\n"
    << "  extra_std_rollpitch_deg = " << extra_std_rollpitch_deg << " deg/step\n"
    << "  vertical                = " << hmcl::common::enumName(vertical, kVerticalNames) << "\n";
}

namespace
{
/** The seed of chunk c's stream at step k (splitmix64 of the three). */
uint32_t streamSeed(uint32_t seed, uint32_t step, uint32_t chunk)
{
  return uint32_t(hmcl::kernels::mix64((uint64_t(seed) << 32 | step) * 0x9E3779B97F4A7C15ull +
                                       chunk * 0xBF58476D1CE4E5B9ull));
}

/** Lower Cholesky factor of a PSD matrix (tiny jitter when it is only semi-definite). */
template <class Matrix>
Matrix choleskyL(const Matrix& C)
{
  Eigen::LLT<Matrix> llt(C);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  Matrix J = C;
  J.diagonal().array() += 1e-12 + 1e-9 * C.diagonal().cwiseAbs().maxCoeff();
  llt.compute(J);
  if (llt.info() != Eigen::Success)
    throw std::runtime_error("motion model: odometry covariance is not positive semi-definite");
  return llt.matrixL();
}

/** Removes z, rx, ry (tangent 2, 3, 4) from a covariance: they are marginalized. */
void dropVertical(Eigen::Matrix<double, 6, 6>& C)
{
  for (int i : {2, 3, 4})
  {
    C.row(i).setZero();
    C.col(i).setZero();
  }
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

const hmcl::maps::CElevationGridMap* CHapticPF::elevationMap() const
{
  if (!map) return nullptr;
  // the first floor map whose height likelihood is in use (not a class map in HL-C mode)
  if (const auto* e = dynamic_cast<const hmcl::maps::CElevationGridMap*>(map))
    return e->providesGeometry() && !e->isEmpty() ? e : nullptr;
  if (const auto* mm = dynamic_cast<const mrpt::maps::CMultiMetricMap*>(map))
    for (const auto& m : mm->maps)
      if (const auto* e = dynamic_cast<const hmcl::maps::CElevationGridMap*>(m.get()))
        if (e->providesGeometry() && !e->isEmpty()) return e;
  return nullptr;
}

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
}

void CHapticPF::resetGaussian(const mrpt::poses::CPose3D& mean,
                              const mrpt::math::CMatrixDouble66& covTangent, std::size_t N)
{
  if (N == 0) throw std::invalid_argument("CHapticPF: particle count must be > 0");
  Eigen::Matrix<double, 6, 6> C0 = covTangent.asEigen();
  Eigen::Matrix3d V0 = Eigen::Matrix3d::Zero();
  if (motion.vertical == TMotionModelOptions::VerticalModel::Marginalized && elevationMap())
  {
    // z, rx, ry are carried as a Gaussian per particle instead of being sampled.
    V0.diagonal() << std::max(C0(2, 2), 1e-12), std::max(C0(3, 3), 1e-14),
        std::max(C0(4, 4), 1e-14);
    dropVertical(C0);
  }
  const Eigen::Matrix<double, 6, 6> L = C0.isZero(0.0) ? C0 : choleskyL(C0);
  prepare(N);
  m_step = 0;
  m_lineage.clear();
  if (lineageLag == 0) m_lineage.reserve(4 * N);
  m_resampled = false;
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
    setParticle(i, x, 0.0, V0);
    if (lineageLag == 0) m_lin[i] = m_lineage.add(x, 0u, LineageStore::kNone);
  }
  if (lineageLag > 0)
  {
    // step 0: every particle its own parent
    for (std::size_t i = 0; i < N; ++i) m_lin[i] = LineageStore::Id(i);
    const hmcl::kernels::TPoseSoA s{m_f[0].data(), m_f[1].data(), m_f[2].data(), m_f[3].data(),
                                    m_f[4].data(), m_f[5].data(), m_f[6].data()};
    hmcl::kernels::packPoses(N, s, m_lin.data(), 0, m_window.open(N));
    m_window.commit(0, true);
  }
  m_ref[0] = mean.x(), m_ref[1] = mean.y(), m_ref[2] = mean.z();
  m_stats = TParticleStats();
  m_stats.mean = mean;
  m_stats.ess = 1;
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
  if (m_essValid) return m_stats.ess;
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
  m_shift = 0;
  m_extremaValid = false;
  m_essValid = false;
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

bool CHapticPF::anyTiledMap() const
{
  const auto tiled = [](const mrpt::maps::CMetricMap* m)
  {
    const auto* g = dynamic_cast<const hmcl::maps::CElevationGridMap*>(m);
    return g && g->isTiled();
  };
  if (const auto* mm = dynamic_cast<const mrpt::maps::CMultiMetricMap*>(map))
    return std::any_of(mm->maps.begin(), mm->maps.end(),
                       [&](const auto& m) { return tiled(m.get()); });
  return tiled(map);
}

void CHapticPF::prediction_and_update_pfStandardProposal(
    const mrpt::obs::CActionCollection* action, const mrpt::obs::CSensoryFrame* observation,
    const mrpt::bayes::CParticleFilter::TParticleFilterOptions& PF_options)
{
  ++m_step;
  // every particle its own parent in this step's ring slot unless the last step resampled
  // (the substitution is the only thing that reorders m_lin)
  const bool ownParents = !m_resampled;
  m_resampled = false;
  m_essValid = m_extremaValid = false;
  // --- odometry increment and its covariance in the tangent space -----------------------
  mrpt::obs::CActionRobotMovement3D::Ptr act;
  if (action) act = action->getActionByClass<mrpt::obs::CActionRobotMovement3D>();
  mrpt::poses::CPose3D delta;
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  if (act)
  {
    delta = act->poseChange.mean;
    C = covToTangent(act->poseChange.cov, delta).asEigen() * motion.cov_scale;
  }
  const double d2r = M_PI / 180.0;
  C(0, 0) += motion.extra_std_xy * motion.extra_std_xy;
  C(1, 1) += motion.extra_std_xy * motion.extra_std_xy;
  C(2, 2) += motion.extra_std_z * motion.extra_std_z;
  C(3, 3) += std::pow(motion.extra_std_rollpitch_deg * d2r, 2);
  C(4, 4) += std::pow(motion.extra_std_rollpitch_deg * d2r, 2);
  C(5, 5) += std::pow(motion.extra_std_yaw_deg * d2r, 2);

  // Marginalizing needs a floor map to update the vertical components with; without one
  // they are sampled like the others.
  const hmcl::maps::CElevationGridMap* em = elevationMap();
  hmcl::obs::CObservationFootContacts::Ptr fc;
  const bool marginal = em && motion.vertical == TMotionModelOptions::VerticalModel::Marginalized;
  if (marginal && observation)
    fc = observation->getObservationByClass<hmcl::obs::CObservationFootContacts>();

  // Marginalized: z/rx/ry noise (tangent 2, 3, 4) goes into each particle's Gaussian.
  hmcl::kernels::TVerticalParams vp;
  if (marginal)
  {
    vp.Q[0] = C(2, 2);
    vp.Q[1] = vp.Q[2] = 0.5 * (C(3, 3) + C(4, 4));
    dropVertical(C);
  }
  // the prediction: delta, and the Cholesky factor over the dimensions with noise
  hmcl::kernels::TPredictParams pp;
  {
    const auto& Rd = delta.getRotationMatrix();
    for (int k = 0; k < 9; ++k) pp.Rd[k] = Rd(k / 3, k % 3);
    pp.td[0] = delta.x(), pp.td[1] = delta.y(), pp.td[2] = delta.z();
    for (int d = 0; d < 6; ++d)
      if (C(d, d) > 0) pp.dims[pp.ndims++] = d;
    if (pp.ndims > 0)
    {
      Eigen::MatrixXd Cs(pp.ndims, pp.ndims);
      for (int a = 0; a < pp.ndims; ++a)
        for (int b = 0; b < pp.ndims; ++b) Cs(a, b) = C(pp.dims[a], pp.dims[b]);
      const Eigen::MatrixXd L = choleskyL(Cs);
      for (int a = 0; a < pp.ndims; ++a)
        for (int b = 0; b <= a; ++b) pp.L[a][b] = L(a, b);
    }
  }
  const double pw = PF_options.powFactor;
  const bool vertical = marginal && fc;
  // Tiled maps weigh the predicted cloud in a dense window of it: the region where every
  // predicted base falls, the cloud's box grown by the increment and the largest
  // translation noise (the normals are truncated at 5.77 sigma: hmcl::kernels::drawNormals)
  std::optional<hmcl::maps::IBatchLikelihood::TPoseRegion> region;
  if (anyTiledMap() && !m_f[0].empty())
  {
    double noise = 0;
    for (int a = 0; a < pp.ndims; ++a)
      if (pp.dims[a] < 3)
        for (int b = 0; b <= a; ++b) noise += 5.77 * std::abs(pp.L[a][b]);
    const double grow =
        std::sqrt(pp.td[0] * pp.td[0] + pp.td[1] * pp.td[1] + pp.td[2] * pp.td[2]) + noise;
    double xa, xb, ya, yb;
    hmcl::kernels::range(m_f[0].size(), m_f[0].data(), xa, xb);
    hmcl::kernels::range(m_f[1].size(), m_f[1].data(), ya, yb);
    region = hmcl::maps::IBatchLikelihood::TPoseRegion{xa - grow, xb + grow, ya - grow, yb + grow};
  }
  hmcl::maps::CElevationGridMap::TGridView gridView;  // keeps a tiled map's window alive
  if (vertical)
  {
    const auto& lo = em->likelihoodOptions;
    const bool ident = hmcl::maps::isIdentityPose(fc->sensorPose);
    double reach = 0;  // the farthest foot from the base
    for (const auto& f : fc->feet)
      if (hmcl::maps::selects(lo.contacts, f))
      {
        auto& p = vp.feet.p[vp.feet.n++];
        if (ident)
          p[0] = f.position.x, p[1] = f.position.y, p[2] = f.position.z;
        else
          fc->sensorPose.composePoint(f.position.x, f.position.y, f.position.z, p[0], p[1], p[2]);
        reach = std::max(reach, std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]));
      }
    gridView = region ? em->kernelGridOver(region->x0 - reach, region->x1 + reach,
                                           region->y0 - reach, region->y1 + reach)
                      : hmcl::maps::CElevationGridMap::TGridView{em->kernelGrid(), nullptr};
    vp.grid = gridView.grid;
    vp.sigma2 = lo.sigma_z * lo.sigma_z;
    vp.rho = lo.rho;
    vp.logRho = std::log(std::max(lo.rho, 1e-300));
    vp.logOutside = std::log(std::max(lo.outside_likelihood, 1e-300));
    vp.pw = pw;
  }

  // The (map, observation) pairs weighed per chunk, chosen once per step: those the map
  // can weigh (the others add exactly 0), minus the foot heights already in the marginal.
  struct Pair
  {
    const mrpt::maps::CMetricMap* map;
    std::unique_ptr<const hmcl::maps::IBatchLikelihood::Batch> batch;  ///< or the generic path
    const mrpt::obs::CObservation* obs;
  };
  std::vector<Pair> pairs;
  if (observation && map)
  {
    std::vector<const mrpt::maps::CMetricMap*> maps;
    if (const auto* mm = dynamic_cast<const mrpt::maps::CMultiMetricMap*>(map))
      for (const auto& m : mm->maps) maps.push_back(m.get());
    else
      maps.push_back(map);
    for (const auto* m : maps)
      for (const auto& o : *observation)
        if (o && m->canComputeObservationLikelihood(*o) &&
            !(marginal && m == em && IS_CLASS(*o, hmcl::obs::CObservationFootContacts)))
        {
          const auto* bl = dynamic_cast<const hmcl::maps::IBatchLikelihood*>(m);
          pairs.push_back(
              {m, bl ? (region ? bl->prepareBatchIn(*o, *region) : bl->prepareBatch(*o)) : nullptr,
               o.get()});
        }
  }

  // --- the per-particle work, in chunks of kChunk particles: each chunk draws from its own
  // stream, seeded by (seed, step, chunk), and its statistics are merged in chunk order, so
  // the result does not depend on how the chunks are spread over threads. ----------------
  const std::size_t N = m_logw.size();
  const std::size_t nChunks = (N + kChunk - 1) / kChunk;
  const double shift = m_shift;
  m_shift = 0;  // folded into m_logw by the chunks below
  std::vector<hmcl::kernels::TMoments> chunkMoments(nChunks);
  // the ring's slot for this step: each chunk writes its poses and parents there once done
  // with them (still in cache), and the slot is committed after the statistics
  LineageWindow::Node* const ring = lineageLag > 0 ? m_window.open(N) : nullptr;
  static_assert(sizeof(LineageWindow::Node) == 32 && sizeof(LineageStore::Id) == 4);
  const long nc = long(nChunks);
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
      float* const P[6] = {m_P[0].data() + off, m_P[1].data() + off, m_P[2].data() + off,
                           m_P[3].data() + off, m_P[4].data() + off, m_P[5].data() + off};
      if (vertical)
        hmcl::kernels::verticalUpdate(vp, n, s, P, logw);
      else if (marginal)
        hmcl::kernels::addVerticalNoise(vp.Q, n, P);
      if (!pairs.empty())
      {
        hmcl::kernels::TPoseBatch b;
        b.n = n, b.x = s.x, b.y = s.y, b.z = s.z;
        b.qw = s.qw, b.qx = s.qx, b.qy = s.qy, b.qz = s.qz;
        // with powFactor 1 (the default) the likelihoods go straight into logw
        double* const acc = pw == 1 ? logw : lik.data();
        if (pw != 1) std::fill(lik.begin(), lik.begin() + long(n), 0.0);
        for (const auto& pr : pairs)
          if (pr.batch)
            pr.batch->addLogLikelihood(b, acc);
          else
            for (std::size_t i = 0; i < n; ++i)
              acc[i] += pr.map->computeObservationLikelihood(*pr.obs, pose(off + i));
        if (pw != 1)
          for (std::size_t i = 0; i < n; ++i) logw[i] += pw * lik[i];
      }
      chunkMoments[c] = hmcl::kernels::moments(n, logw, s, m_ref, w.data());
      if (ring) hmcl::kernels::packPoses(n, s, m_lin.data() + off, uint32_t(off), ring + off);
    }
  }
  // --- the step's statistics, merged in chunk order ----------------------------------------
  hmcl::kernels::TMoments m;
  std::size_t best = 0;
  for (std::size_t c = 0; c < nChunks; ++c)
  {
    m.merge(chunkMoments[c]);
    const std::size_t b = c * kChunk + chunkMoments[c].best;
    if (m_logw[b] > m_logw[best]) best = b;
  }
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
  m_essValid = true;
  m_maxLogW = m.maxLogW, m_minLogW = m.minLogW;
  m_extremaValid = N > 0;
  if (ring)
    m_window.commit(best, ownParents);
  else
    extendLineage();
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
