// SPDX-License-Identifier: BSD-3-Clause
#pragma once
#include <cmath>
#include <cstdint>

namespace hmcl::pf
{
struct TRecoveryOptions;

/** Lost detection from l_k, the log of a step's mean observation likelihood (doc/filter.md,
 *  "Lost and found"): l_k's long-term mean and spread, and the long- and short-term shares
 *  of surprising steps, those whose l_k falls `surprise` spreads below the mean. The
 *  averages start as running means (1/k) until 1/k falls below their alpha; after the
 *  warm-up the mean and spread learn from each step's deviation winsorized at `surprise`
 *  spreads, so a run of misfits (a lost cloud) cannot widen the spread until nothing is
 *  surprising any more. */
class LostDetector
{
 public:
  /** Forgets every step (the filter starts again). */
  void reset() { *this = LostDetector(); }
  /** Learns one step's l_k (finite); returns whether it was surprising, judged by the mean
   *  and spread before it. */
  bool update(double l, const TRecoveryOptions& o);
  /** After the warm-up, the short-term share of surprising steps exceeds the long-term one
   *  by `margin`. */
  bool lost(const TRecoveryOptions& o) const;
  /** The short-term share back to the long-term one (as nav2 AMCL resets its averages after
   *  injecting): the next burst waits for new surprising steps. */
  void settle() { m_fast = m_slow; }

  double mean() const { return m_mean; }
  double sd() const { return std::sqrt(m_var); }
  double slow() const { return m_slow; }
  double fast() const { return m_fast; }
  uint32_t steps() const { return m_steps; }

 private:
  uint32_t m_steps = 0;
  double m_mean = 0, m_var = 0;   ///< l_k's long-term mean and variance
  double m_slow = 0, m_fast = 0;  ///< shares of surprising steps
};

}  // namespace hmcl::pf
