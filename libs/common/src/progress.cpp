// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/progress.h>
#include <unistd.h>

#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace hmcl::common
{
ProgressLine::ProgressLine(std::string label, std::size_t total, std::ostream& out,
                           double minPeriodSec)
    : m_label(std::move(label)),
      m_total(total),
      m_out(out),
      m_minPeriod(minPeriodSec),
      m_tty(&out == &std::cerr ? ::isatty(STDERR_FILENO)
                               : (&out == &std::cout && ::isatty(STDOUT_FILENO))),
      m_start(Clock::now()),
      m_last(m_start)
{
}

void ProgressLine::update(std::size_t done, const std::string& extra)
{
  m_done = done;
  const auto now = Clock::now();
  const double since = std::chrono::duration<double>(now - m_last).count();
  if (since < (m_tty ? 0.2 : m_minPeriod)) return;
  m_last = now;
  print(false, extra);
}

void ProgressLine::finish(const std::string& extra)
{
  if (m_total) m_done = m_total;
  print(true, extra);
}

void ProgressLine::print(bool final, const std::string& extra)
{
  const double el = std::chrono::duration<double>(Clock::now() - m_start).count();
  const double rate = el > 0 ? double(m_done) / el : 0.0;
  std::ostringstream s;
  s << m_label << ": " << m_done;
  if (m_total) s << "/" << m_total << " (" << (100 * m_done / m_total) << "%)";
  if (rate >= 10 || rate == 0)
    s << std::fixed << std::setprecision(0) << ", " << rate << "/s";
  else if (rate >= 1)
    s << std::fixed << std::setprecision(1) << ", " << rate << "/s";
  else
    s << std::fixed << std::setprecision(1) << ", " << 1.0 / rate << " s each";
  s << std::setprecision(1);
  if (final)
    s << ", " << el << " s total";
  else if (rate > 0 && m_total)
    s << ", ETA " << double(m_total - m_done) / rate << " s";
  if (!extra.empty()) s << ", " << extra;
  if (m_tty)
    m_out << "\r" << s.str() << "\033[K" << (final ? "\n" : "") << std::flush;
  else
    m_out << s.str() << "\n" << std::flush;
}

}  // namespace hmcl::common
