// SPDX-License-Identifier: BSD-3-Clause
#pragma once
#include <cstddef>
#include <vector>

namespace hmcl::pf
{
struct TRecoveryOptions;

/** The sequential test between the tracked particles and a recovery burst's rival
 *  (doc/filter.md, "Lost and found"): the rival's log-odds start at its prior,
 *  log(max_share / (1 - max_share)), and add each step's log Bayes factor, l_k under the
 *  rival minus l_k under the tracked set. The rival is adopted once its log-odds have stayed
 *  at `accept` or more for the last `hold` steps, are no lower than `hold` steps before
 *  (still gaining: a stretch where the truth fits badly gives a lead that its end takes
 *  back), and the test has run `min_steps`; it is dropped at -`reject` or after
 *  `max_steps`. */
class RivalTest
{
 public:
  enum class Verdict
  {
    Undecided,
    Adopt,
    Drop
  };
  /** A new rival. */
  void start(const TRecoveryOptions& o);
  /** One step: l_k under the rival and under the tracked set (NaN: no observation, 0). */
  Verdict step(double rivalLogLik, double trackedLogLik, const TRecoveryOptions& o);
  double logOdds() const { return m_logOdds; }
  int steps() const { return m_steps; }

 private:
  double m_logOdds = 0;
  int m_steps = 0;                ///< steps tested
  std::vector<double> m_history;  ///< the log-odds of the last `hold` + 1 steps
};

}  // namespace hmcl::pf
