// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/kernels/kernels.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/random/RandomGenerators.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hmcl::pf
{
namespace
{
constexpr double kD2R = M_PI / 180.0;
using InitMode = TInitOptions::Mode;
const hmcl::common::TEnumName<InitMode> kInitModes[] = {{InitMode::Gaussian, "gaussian"},
                                                        {InitMode::Uniform, "uniform"}};
}  // namespace

// --- options ---------------------------------------------------------------------------
mrpt::poses::CPose3D TInitOptions::pose() const
{
  return mrpt::poses::CPose3D(x, y, z, yaw_deg * kD2R, pitch_deg * kD2R, roll_deg * kD2R);
}

mrpt::poses::CPose3D TInitOptions::withOffset(const mrpt::poses::CPose3D& p) const
{
  return mrpt::poses::CPose3D(p.x() + offset_x, p.y() + offset_y, p.z() + offset_z,
                              p.yaw() + offset_yaw_deg * kD2R, p.pitch(), p.roll());
}

mrpt::math::CMatrixDouble66 TInitOptions::covTangent() const
{
  mrpt::math::CMatrixDouble66 c;
  c.setZero();
  c(0, 0) = c(1, 1) = std_xy * std_xy;
  c(2, 2) = std_z * std_z;
  c(3, 3) = c(4, 4) = std::pow(std_rollpitch_deg * kD2R, 2);
  c(5, 5) = std::pow(std_yaw_deg * kD2R, 2);
  return c;
}

void TInitOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s)
{
  using hmcl::common::readDoubleInRange;
  hmcl::common::checkKnownKeys(
      c, s,
      {"mode", "region", "from_ground_truth", "x", "y", "z", "yaw_deg", "pitch_deg", "roll_deg",
       "std_xy", "std_z", "std_yaw_deg", "std_rollpitch_deg", "offset_x", "offset_y", "offset_z",
       "offset_yaw_deg"});
  mode = hmcl::common::enumValue(
      c.read_string(s, "mode", enumName(mode, kInitModes)), kInitModes, "mode",
      "file " + hmcl::common::configFileName(c) + ", section [" + s + "]");
  region = readRegion(c, s, "region", region);
  from_ground_truth = c.read_bool(s, "from_ground_truth", from_ground_truth);
  x = readDoubleInRange(c, s, "x", x, -1e7, 1e7);
  y = readDoubleInRange(c, s, "y", y, -1e7, 1e7);
  z = readDoubleInRange(c, s, "z", z, -1e7, 1e7);
  yaw_deg = readDoubleInRange(c, s, "yaw_deg", yaw_deg, -360, 360);
  pitch_deg = readDoubleInRange(c, s, "pitch_deg", pitch_deg, -90, 90);
  roll_deg = readDoubleInRange(c, s, "roll_deg", roll_deg, -180, 180);
  std_xy = readDoubleInRange(c, s, "std_xy", std_xy, 0, 100);
  std_z = readDoubleInRange(c, s, "std_z", std_z, 0, 100);
  std_yaw_deg = readDoubleInRange(c, s, "std_yaw_deg", std_yaw_deg, 0, 180);
  std_rollpitch_deg = readDoubleInRange(c, s, "std_rollpitch_deg", std_rollpitch_deg, 0, 90);
  offset_x = readDoubleInRange(c, s, "offset_x", offset_x, -1e3, 1e3);
  offset_y = readDoubleInRange(c, s, "offset_y", offset_y, -1e3, 1e3);
  offset_z = readDoubleInRange(c, s, "offset_z", offset_z, -1e3, 1e3);
  offset_yaw_deg = readDoubleInRange(c, s, "offset_yaw_deg", offset_yaw_deg, -180, 180);
}

void TInitOptions::dumpToTextStream(std::ostream& o) const
{
  if (mode == Mode::Uniform)
  {
    o << "  mode = uniform over ";
    if (region)
      o << "[" << region->x0 << ", " << region->x1 << "] x [" << region->y0 << ", " << region->y1
        << "] m";
    else
      o << "the maps' extent";
    o << ", z from the floor; std_z = " << std_z << " m, std_rollpitch = " << std_rollpitch_deg
      << " deg\n";
    return;
  }
  o << "  mode = gaussian\n";
  o << "  from_ground_truth = " << (from_ground_truth ? "true" : "false") << "\n";
  if (!from_ground_truth)
    o << "  x0 = [" << x << " " << y << " " << z << "] m, ypr = [" << yaw_deg << " " << pitch_deg
      << " " << roll_deg << "] deg\n";
  if (offset_x || offset_y || offset_z || offset_yaw_deg)
    o << "  offset = [" << offset_x << " " << offset_y << " " << offset_z << "] m, "
      << offset_yaw_deg << " deg\n";
  o << "  std_xy = " << std_xy << " m, std_z = " << std_z << " m, std_yaw = " << std_yaw_deg
    << " deg, std_rollpitch = " << std_rollpitch_deg << " deg\n";
}

void TEstimateOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                          const std::string& s)
{
  hmcl::common::checkKnownKeys(c, s, {"zonly_xy_std", "lineage_lag", "dominant_mode_weight"});
  dominant_mode_weight =
      hmcl::common::readDoubleInRange(c, s, "dominant_mode_weight", dominant_mode_weight, 0.5, 1.0);
  lineage_lag = int(hmcl::common::readDoubleInRange(c, s, "lineage_lag", lineage_lag, 0, 1e9));
  zonly_xy_std = hmcl::common::readDoubleInRange(c, s, "zonly_xy_std", zonly_xy_std, 0, 1e6);
}

void TEstimateOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  zonly_xy_std = " << zonly_xy_std
    << " m\n  dominant_mode_weight = " << dominant_mode_weight
    << "\n  lineage_lag  = " << lineage_lag << " steps (fixed-lag X*_k; 0 = exact)\n";
}

void TLocalizerOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c)
{
  const std::string file = hmcl::common::configFileName(c);
  hmcl::common::checkKnownKeys(
      c, "PF_options",
      {"PF_algorithm", "resamplingMethod", "adaptiveSampleSize", "BETA", "sampleSize", "powFactor",
       "max_loglikelihood_dyn_range", "pfAuxFilterOptimal_MaximumSearchSamples",
       "pfAuxFilterStandard_FirstStageWeightsMonteCarlo", "pfAuxFilterOptimal_MLE"});
  if (!c.sectionExists("PF_options"))
    throw std::runtime_error("file " + file + ": missing section [PF_options]");
  for (const char* k : {"adaptiveSampleSize", "BETA", "sampleSize"})
    hmcl::common::requireKey(c, "PF_options", k);
  try
  {
    pf.loadFromConfigFile(c, "PF_options");
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error("file " + file + ", section [PF_options]: " + e.what());
  }
  kld.reset();
  if (pf.adaptiveSampleSize)
  {
    hmcl::common::checkKnownKeys(
        c, "KLD_options",
        {"KLD_binSize_XY", "KLD_binSize_PHI", "KLD_delta", "KLD_epsilon", "KLD_minSampleSize",
         "KLD_maxSampleSize", "KLD_minSamplesPerBin"});
    mrpt::slam::TKLDParams k;
    try
    {
      k.loadFromConfigFile(c, "KLD_options");
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error("file " + file + ", section [KLD_options]: " + e.what());
    }
    const std::string where = "file " + file + ", section [KLD_options]: ";
    if (!(k.KLD_binSize_XY > 0) || !(k.KLD_binSize_PHI > 0))
      throw std::runtime_error(where + "KLD_binSize_XY and KLD_binSize_PHI must be > 0");
    if (!(k.KLD_delta > 0 && k.KLD_delta < 1) || !(k.KLD_epsilon > 0 && k.KLD_epsilon < 1))
      throw std::runtime_error(where + "KLD_delta and KLD_epsilon must be in (0, 1)");
    if (k.KLD_minSampleSize < 1 || k.KLD_maxSampleSize < k.KLD_minSampleSize)
      throw std::runtime_error(where + "need 1 <= KLD_minSampleSize <= KLD_maxSampleSize");
    if (k.KLD_minSamplesPerBin != 0)
      throw std::runtime_error(where + "KLD_minSamplesPerBin is not supported (0 only)");
    kld = k;
    // MRPT's own KLD path is not used: the filter adapts the count at its resamplings
    pf.adaptiveSampleSize = false;
  }
  if (pf.PF_algorithm != mrpt::bayes::CParticleFilter::pfStandardProposal)
    throw std::runtime_error("file " + file +
                             ", section [PF_options]: PF_algorithm must be pfStandardProposal");
  if (pf.sampleSize < 1)
    throw std::runtime_error("file " + file + ", section [PF_options]: sampleSize must be >= 1");
  if (!(pf.BETA >= 0 && pf.BETA <= 1))
    throw std::runtime_error("file " + file + ", section [PF_options]: BETA must be in [0, 1]");
  motion.loadFromConfigFile(c, "MotionModel");
  init.loadFromConfigFile(c, "Initialization");
  estimate.loadFromConfigFile(c, "Estimate");
  recovery.loadFromConfigFile(c, "Recovery");
  hmcl::common::checkKnownKeys(c, "Execution", {"threads"});
  threads = int(hmcl::common::readDoubleInRange(c, "Execution", "threads", threads, 1, 256));
}

void TLocalizerOptions::dumpToTextStream(std::ostream& o) const
{
  o << "[PF_options]\n"
    << "  PF_algorithm     = pfStandardProposal\n"
    << "  resamplingMethod = "
    << mrpt::typemeta::TEnumType<mrpt::bayes::CParticleFilter::TParticleResamplingAlgorithm>::
           value2name(pf.resamplingMethod)
    << "\n  sampleSize       = " << pf.sampleSize << "\n  BETA             = " << pf.BETA
    << " (resample when ESS/N < BETA)\n  powFactor        = " << pf.powFactor << "\n"
    << "  adaptiveSampleSize = " << (kld ? "true (KLD)" : "false") << "\n";
  if (kld)
    o << "[KLD_options]\n  KLD_binSize_XY = " << kld->KLD_binSize_XY
      << " m, KLD_binSize_PHI = " << kld->KLD_binSize_PHI * 180 / M_PI
      << " deg\n  KLD_delta = " << kld->KLD_delta << ", KLD_epsilon = " << kld->KLD_epsilon
      << "\n  KLD_minSampleSize = " << kld->KLD_minSampleSize
      << ", KLD_maxSampleSize = " << kld->KLD_maxSampleSize << "\n";
  o << "[MotionModel]\n";
  motion.dumpToTextStream(o);
  o << "[Initialization]\n";
  init.dumpToTextStream(o);
  o << "[Estimate]\n";
  estimate.dumpToTextStream(o);
  o << "[Recovery]\n";
  recovery.dumpToTextStream(o);
  o << "[Execution]\n  threads = " << threads << " (the result does not depend on it)\n"
    << "  kernels built for " << hmcl::kernels::isa() << "\n";
}

// --- localizer -------------------------------------------------------------------------
CHapticLocalizer::CHapticLocalizer(const TLocalizerOptions& opts,
                                   std::shared_ptr<const mrpt::maps::CMetricMap> map, uint32_t seed)
    : m_opts(opts), m_map(std::move(map))
{
  m_pf.m_options = m_opts.pf;
  m_pdf.map = m_map.get();
  m_pdf.motion = m_opts.motion;
  m_pdf.threads = m_opts.threads;
  m_pdf.lineageLag = uint32_t(m_opts.estimate.lineage_lag);
  m_pdf.kld = m_opts.kld;
  m_pdf.recovery = m_opts.recovery;
  m_pdf.seed(seed);
  // Resampling draws from MRPT's global generator: seed it too, for reproducible runs.
  mrpt::random::getRandomGenerator().randomize(seed + 0x9e3779b9u);
}

void CHapticLocalizer::initialize(const mrpt::poses::CPose3D& x0)
{
  m_pdf.resetGaussian(x0, m_opts.init.covTangent(), std::size_t(m_opts.pf.sampleSize));
  m_lastEstimate = x0;
  m_initialized = true;
}

void CHapticLocalizer::initializeUniform(const mrpt::obs::CSensoryFrame& first, double z0)
{
  m_pdf.resetUniform(std::size_t(m_opts.pf.sampleSize), &first, m_opts.init.covTangent(), z0,
                     m_opts.init.region);
  m_lastEstimate = m_pdf.lastStats().mean;
  m_initialized = true;
}

TStepResult CHapticLocalizer::step(const mrpt::obs::CActionCollection& acts,
                                   const mrpt::obs::CSensoryFrame& sf)
{
  if (!m_initialized) throw std::logic_error("CHapticLocalizer::step() before initialize()");
  // The weight statistics and the weighted moments come from the filter's own pass over
  // the particles (before resampling, as a weighted estimate should); MRPT's optional stats
  // would walk the particles twice more through virtual calls.
  m_pf.executeOn(m_pdf, &acts, &sf, nullptr);
  const TParticleStats& st = m_pdf.lastStats();

  TStepResult r;
  r.ess = st.ess;
  r.weights_variance = st.weightsVariance;
  r.resampled = m_pdf.resampledLastStep();
  r.mean = st.mean;
  r.std_x = std::sqrt(st.var_x);
  r.std_y = std::sqrt(st.var_y);
  r.std_z = std::sqrt(st.var_z);
  r.std_yaw_deg = st.std_yaw / kD2R;
  r.std_xy = std::sqrt(0.5 * (st.var_x + st.var_y));
  r.particles = m_pdf.size();
  r.fit = m_pdf.fit();

  // Estimate policy (paper Sec. 5.1): full update when the xy spread is small, else
  // propagate the previous estimate with the odometry and correct z only.
  // The modes of the cloud: with one that dominates and is compact, its mean.
  // A compact cloud is one mode (its moments, from the step's pass); the search over cells
  // runs when the cloud is wide, where it matters.
  if (r.std_xy <= m_opts.estimate.zonly_xy_std && r.std_yaw_deg <= 10)
  {
    THypothesis h;
    h.weight = 1;
    h.particles = m_pdf.size();
    h.x = r.mean.x(), h.y = r.mean.y(), h.yaw = r.mean.yaw();
    h.cov.diagonal() << st.var_x, st.var_y, st.std_yaw * st.std_yaw;
    r.hypotheses.push_back(h);
  }
  else
    r.hypotheses = m_pdf.hypotheses();
  // a wide cloud reports its heaviest mode's mean where that dominates and is compact, and
  // at the step that adopted a rival, where the z-only fallback would carry on from the
  // estimate the test has just rejected
  const bool dominant = !r.hypotheses.empty() &&
                        r.hypotheses[0].weight >= m_opts.estimate.dominant_mode_weight &&
                        r.hypotheses[0].stdXY() <= m_opts.estimate.zonly_xy_std;
  const THypothesis* mode =
      !r.hypotheses.empty() && (dominant || r.fit.adopted) ? &r.hypotheses[0] : nullptr;
  if (r.std_xy <= m_opts.estimate.zonly_xy_std)
    r.estimate = r.mean;
  else if (mode)
  {
    r.fromMode = true;
    r.estimate = mrpt::poses::CPose3D(mode->x, mode->y, r.mean.z(), mode->yaw, r.mean.pitch(),
                                      r.mean.roll());
  }
  else
  {
    r.zonly = true;
    mrpt::poses::CPose3D delta;
    if (auto a = acts.getActionByClass<mrpt::obs::CActionRobotMovement3D>())
      delta = a->poseChange.mean;
    r.estimate = m_lastEstimate + delta;
    r.estimate.z(r.mean.z());
  }
  m_lastEstimate = r.estimate;
  return r;
}

std::vector<mrpt::poses::CPose3D> CHapticLocalizer::bestTrajectory() const
{
  std::vector<mrpt::poses::CPose3D> out;
  if (m_pdf.size() == 0) return out;
  std::size_t best = 0;
  for (std::size_t i = 1; i < m_pdf.size(); ++i)
    if (m_pdf.logWeight(i) > m_pdf.logWeight(best)) best = i;
  for (const auto& p : m_pdf.trajectory(best)) out.emplace_back(p);
  return out;
}

}  // namespace hmcl::pf
