// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <chrono>
#include <cstddef>
#include <iosfwd>
#include <string>

namespace hmcl::common
{
/** A one-line progress report: "label: 1200/3600 steps (33%), 850 steps/s, ETA 2.8 s"
 *  (total 0: an open-ended count, "label: 1200, 850/s").
 *  Rewrites its line on a terminal; prints at most every `minPeriodSec` otherwise. */
class ProgressLine
{
 public:
  ProgressLine(std::string label, std::size_t total, std::ostream& out, double minPeriodSec = 1.0);
  /** Report that `done` units have completed. */
  void update(std::size_t done, const std::string& extra = {});
  /** Final line with the total time. */
  void finish(const std::string& extra = {});

 private:
  using Clock = std::chrono::steady_clock;
  std::string m_label;
  std::size_t m_total;
  std::ostream& m_out;
  double m_minPeriod;
  bool m_tty;
  Clock::time_point m_start, m_last;
  std::size_t m_done = 0;
  void print(bool final, const std::string& extra);
};

}  // namespace hmcl::common
