// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/pf/CHapticPF.h>
#include <hmcl/pf/LostDetector.h>

#include <algorithm>

namespace hmcl::pf
{
bool LostDetector::update(double l, const TRecoveryOptions& o)
{
  const double k = double(++m_steps);
  const double as = std::max(o.alpha_slow, 1 / k), af = std::max(o.alpha_fast, 1 / k);
  const double sd = std::sqrt(m_var);
  const bool surprising = k > 1 && l < m_mean - o.surprise * sd;
  if (k == 1)
  {
    m_mean = l, m_var = 0, m_slow = m_fast = 0;
    return surprising;
  }
  const double bad = surprising ? 1 : 0, lim = o.surprise * sd,
               d = m_steps > uint32_t(o.warmup) && lim > 0 ? std::clamp(l - m_mean, -lim, lim)
                                                           : l - m_mean;
  m_slow += as * (bad - m_slow);
  m_fast += af * (bad - m_fast);
  m_mean += as * d;
  m_var = (1 - as) * (m_var + as * d * d);
  return surprising;
}

bool LostDetector::lost(const TRecoveryOptions& o) const
{
  return m_steps > uint32_t(o.warmup) && m_fast - m_slow > o.margin;
}

}  // namespace hmcl::pf
