// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/pf/CHapticPF.h>
#include <hmcl/pf/RivalTest.h>

#include <algorithm>
#include <cmath>

namespace hmcl::pf
{
void RivalTest::start(const TRecoveryOptions& o)
{
  m_logOdds = std::log(o.max_share / (1 - o.max_share));
  m_steps = 0;
  m_history.assign(std::size_t(o.hold) + 1, 0.0);
}

RivalTest::Verdict RivalTest::step(double lr, double lt, const TRecoveryOptions& o)
{
  ++m_steps;
  if (std::isfinite(lr) || std::isfinite(lt))
    m_logOdds +=
        std::max(std::isnan(lr) ? 0.0 : lr, -1e6) - std::max(std::isnan(lt) ? 0.0 : lt, -1e6);
  const std::size_t ring = m_history.size(), hold = ring - 1, k = std::size_t(m_steps);
  const auto at = [&](std::size_t stepsAgo) { return m_history[(k - stepsAgo) % ring]; };
  m_history[k % ring] = m_logOdds;
  bool held = k >= hold;
  for (std::size_t j = 0; held && j < hold; ++j) held = at(j) >= o.accept;
  const bool gaining = k <= hold || m_logOdds >= at(hold);
  if (m_steps >= o.min_steps && held && gaining) return Verdict::Adopt;
  if (m_logOdds <= -o.reject || m_steps >= o.max_steps) return Verdict::Drop;
  return Verdict::Undecided;
}

}  // namespace hmcl::pf
