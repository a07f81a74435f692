// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/hwdrivers/StateStreamGenerator.h>
#include <hmcl/hwdrivers/odometry_cov.h>
#include <hmcl/obs/increment_cov.h>
#include <mrpt/poses/Lie/SE.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hmcl::hwdrivers
{
namespace
{
using SE3 = mrpt::poses::Lie::SE<3>;

/** a (+) Exp(s Log(a^-1 b)): the geodesic from a (s = 0) to b (s = 1). */
mrpt::poses::CPose3D interpolate(const mrpt::poses::CPose3D& a, const mrpt::poses::CPose3D& b,
                                 double s)
{
  if (s <= 0) return a;
  if (s >= 1) return b;
  auto e = SE3::log(b - a);
  for (auto& v : e) v *= s;
  return a + SE3::exp(e);
}

double smoothstep(double u)
{
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3 - 2 * u);
}

mrpt::math::TPoint3D toWorld(const mrpt::poses::CPose3D& T, const mrpt::math::TPoint3Df& p)
{
  return T.composePoint(mrpt::math::TPoint3D(p.x, p.y, p.z));
}

protocol::Contact contactOf(const hmcl::obs::TFootState& f)
{
  if (!f.contact) return protocol::Contact::None;
  return f.probe ? protocol::Contact::Probe : protocol::Contact::Standing;
}

float forceOf(const hmcl::obs::TFootState& f)
{
  return f.contact
             ? std::sqrt(f.force.x * f.force.x + f.force.y * f.force.y + f.force.z * f.force.z)
             : 0.0f;
}
}  // namespace

StateStreamGenerator::StateStreamGenerator(std::vector<TEmulatedStep> steps,
                                           const TStreamOptions& o)
    : m_steps(std::move(steps)), m_o(o)
{
  if (m_steps.empty()) throw std::invalid_argument("StateStreamGenerator: no steps");
  if (o.rate_hz <= 0) throw std::invalid_argument("StateStreamGenerator: rate_hz must be > 0");
  m_rng.randomize(o.seed);
  const double dt = 1.0 / o.rate_hz;
  m_t0 = std::floor((m_steps.front().t - o.stand_before_s) / dt) * dt;
  for (const auto& s : m_steps)
  {
    // touchdowns on the STATE grid (sample indices), strictly increasing
    auto n = uint64_t(std::max(0.0, std::ceil((s.t - m_t0) / dt - 1e-6)));
    if (!m_nq.empty()) n = std::max(n, m_nq.back() + 1);
    m_nq.push_back(n);
    m_tq.push_back(timeOf(n));
    m_hasFt = m_hasFt || !s.feet.touchdownSignal.empty();
  }
  for (std::size_t k = 0; k < m_steps.size(); ++k)
  {
    const double interval = k + 1 < m_tq.size() ? m_tq[k + 1] - m_tq[k] : o.stand_after_s;
    m_holdEnd.push_back(m_tq[k] + std::min(o.max_hold_s, o.hold_share * interval));
  }
  m_nEnd = m_nq.back() + uint64_t(std::llround(o.stand_after_s * o.rate_hz));
  m_tEnd = timeOf(m_nEnd);
  m_lastTouchdown.resize(m_steps.size());
  for (std::size_t k = 0; k < m_steps.size(); ++k)
  {
    m_lastTouchdown[k] = k > 0 ? m_lastTouchdown[k - 1] : std::array<int, 4>{-1, -1, -1, -1};
    const int f = m_steps[k].feet.touchdownFoot;
    if (f >= 0 && f < 4) m_lastTouchdown[k][std::size_t(f)] = int(k);
  }
  // the covariance the robot reports: zero at the start (initialized from motion capture)
  m_sigma.resize(m_steps.size());
  m_Q.resize(m_steps.size());
  m_sigma[0].setZero();
  m_Q[0].setZero();
  for (std::size_t k = 1; k < m_steps.size(); ++k)
  {
    const auto D = m_steps[k].odometry - m_steps[k - 1].odometry;
    const Eigen::Matrix<double, 6, 6> A = adjoint(-D).asEigen();
    m_Q[k] = hmcl::obs::covToTangent(m_steps[k].cov, D);
    m_sigma[k].asEigen() = A * m_sigma[k - 1].asEigen() * A.transpose() + m_Q[k].asEigen();
  }
  m_settled.resize(m_steps.size());
  for (std::size_t k = 0; k < m_steps.size(); ++k)
  {
    const auto& sig = m_steps[k].feet.touchdownSignal;
    auto& ft = m_settled[k];
    ft = {0, 0, 0, 0, 0, 0};
    const std::size_t n = std::min<std::size_t>(10, sig.size());
    for (std::size_t r = sig.size() - n; r < sig.size(); ++r)
      for (std::size_t a = 0; a < 6; ++a) ft[a] += sig[r][a] / float(n);
  }
  m_nextMocap = m_t0;
}

double StateStreamGenerator::progress(double t, std::size_t k) const
{
  if (k == 0 || t >= m_tq[k]) return 1.0;  // same grid: exact once the touchdown is reached
  return smoothstep((t - m_holdEnd[k - 1]) / (m_tq[k] - m_holdEnd[k - 1]));
}

mrpt::poses::CPose3D StateStreamGenerator::truthAt(double t, std::size_t k) const
{
  if (k == 0) return m_steps[0].truth;
  return interpolate(m_steps[k - 1].truth, m_steps[k].truth, progress(t, k));
}

bool StateStreamGenerator::next(protocol::Message& m, std::size_t& step)
{
  const double t = timeOf(m_n);
  if (m_n > m_nEnd) return false;
  // the interval of step k: (t_{k-1}, t_k]; k = 0 up to the first touchdown
  while (m_k + 1 < m_nq.size() && m_n > m_nq[m_k]) ++m_k;
  const std::size_t k = m_k;
  step = k;
  m.header = {};
  m.header.stamp_ns = int64_t(std::llround(t * 1e9));
  if (m_o.mocap_hz > 0 && !m_mocapPending && t >= m_nextMocap - 1e-6 / m_o.rate_hz)
  {
    m_mocapPending = true;
    m.header.type = protocol::MsgType::Mocap;
    m.body = protocol::MocapMsg{toPose7(truthAt(t, k))};
    m_t = t;
    return true;
  }
  if (m_mocapPending)
  {
    m_mocapPending = false;
    ++m_nMocap;
    m_nextMocap = m_t0 + double(m_nMocap) / m_o.mocap_hz;
  }
  m.header.type = protocol::MsgType::State;
  protocol::StateMsg s;
  stateAt(t, k, s);
  m.body = s;
  m_t = t;
  ++m_n;
  return true;
}

void StateStreamGenerator::stateAt(double t, std::size_t k, protocol::StateMsg& s)
{
  const bool reached = k == 0 || t >= m_tq[k];  // step k's touchdown has happened (same grid)
  const std::size_t kp = k == 0 ? 0 : k - 1;
  const auto& A = m_steps[kp];
  const auto& B = m_steps[k];
  const double s01 = progress(t, k);
  const mrpt::poses::CPose3D T = reached ? B.truth : interpolate(A.truth, B.truth, s01);
  const mrpt::poses::CPose3D O = reached ? B.odometry : interpolate(A.odometry, B.odometry, s01);
  s.pose = toPose7(O);
  s.has_cov = m_o.covariance;
  if (s.has_cov)
  {
    mrpt::math::CMatrixDouble66 S;
    if (reached)
      S = m_sigma[k];
    else
    {
      const auto D = O - A.odometry;
      const Eigen::Matrix<double, 6, 6> Ad = adjoint(-D).asEigen();
      S.asEigen() = Ad * m_sigma[kp].asEigen() * Ad.transpose() + s01 * m_Q[k].asEigen();
    }
    s.cov = packCov(S);
  }
  const int swing = reached ? -1 : B.feet.touchdownFoot;
  const double liftAt = m_holdEnd[kp];
  const mrpt::poses::CPose3D Tinv = -T;
  for (std::size_t f = 0; f < 4; ++f)
  {
    auto& fs = s.feet[f];
    const auto& fa = A.feet.feet[f];
    const auto& fb = B.feet.feet[f];
    mrpt::math::TPoint3D local;
    if (reached)
      local = mrpt::math::TPoint3D(fb.position.x, fb.position.y, fb.position.z);
    else if (int(f) == swing)
    {
      // the swinging foot: from its lift-off point to its touchdown point, on an arc
      const double u = std::clamp((t - liftAt) / (m_tq[k] - liftAt), 0.0, 1.0);
      const auto wa = toWorld(A.truth, fa.position), wb = toWorld(B.truth, fb.position);
      mrpt::math::TPoint3D w = wa + (wb - wa) * u;
      w.z += m_o.swing_height * std::sin(M_PI * u);
      Tinv.composePoint(w, local);
    }
    else
    {
      // a stance foot stays where it is in the world; its measurement error blends
      mrpt::math::TPoint3D la, lb;
      Tinv.composePoint(toWorld(A.truth, fa.position), la);
      Tinv.composePoint(toWorld(B.truth, fb.position), lb);
      local = la * (1 - s01) + lb * s01;
    }
    fs.position = {float(local.x), float(local.y), float(local.z)};

    // contact: the step's flags once reached, the previous step's before; the swinging foot
    // is in the air from its lift-off
    const bool swingingNow = int(f) == swing && t >= liftAt;
    const auto& flags = reached ? fb : fa;
    const protocol::Contact c = swingingNow ? protocol::Contact::None : contactOf(flags);
    fs.contact = m_o.contact_state ? c : protocol::Contact::Unknown;
    // normal force, ramped at touchdown and at lift-off
    float fn = swingingNow ? 0.0f : forceOf(flags);
    // the step of this foot's last touchdown (-1: standing since the start)
    const int j = m_lastTouchdown[reached ? k : kp][f];
    if (c != protocol::Contact::None && m_o.force_ramp_s > 0)
    {
      if (j >= 0) fn *= float(std::clamp((t - m_tq[std::size_t(j)]) / m_o.force_ramp_s, 0.0, 1.0));
      if (int(f) == B.feet.touchdownFoot && !reached)
        fn *= float(std::clamp((liftAt - t) / m_o.force_ramp_s, 0.0, 1.0));
    }
    fs.normal_force = fn;

    fs.ft_valid = m_hasFt;
    if (m_hasFt)
    {
      std::array<float, 6> ft{0, 0, 0, 0, 0, 0};
      if (c != protocol::Contact::None)
      {
        static const std::vector<hmcl::obs::TFTSample> kNone;
        const auto& sig = j >= 0 ? m_steps[std::size_t(j)].feet.touchdownSignal : kNone;
        if (!sig.empty())
        {
          const auto i = std::size_t(m_n - m_nq[std::size_t(j)]);  // samples since touchdown
          if (i < sig.size())
            ft = sig[i];
          else
          {
            // after the recorded touchdown: the settled load of its last samples
            ft = m_settled[std::size_t(j)];
            for (auto& v : ft) v += float(m_o.ft_noise * m_rng.drawGaussian1D_normalized());
          }
        }
        else
          ft[2] = fn;
      }
      else
        for (auto& v : ft) v = float(m_o.ft_noise * m_rng.drawGaussian1D_normalized());
      fs.ft = ft;
    }
  }
}
}  // namespace hmcl::hwdrivers
