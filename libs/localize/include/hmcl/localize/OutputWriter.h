// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/eval/trajectory.h>
#include <hmcl/localize/LocalizeResult.h>
#include <hmcl/localize/csv_table.h>
#include <hmcl/pf/CHapticLocalizer.h>

#include <cstddef>
#include <fstream>
#include <iosfwd>
#include <memory>
#include <string>

namespace hmcl::localize
{
/** A step as the per-step outputs record it. */
struct TStepRecord
{
  std::size_t k;
  double t;  ///< [s] the foot contacts' stamp (the step index when there are none)
  std::size_t contacts, probes;  ///< feet in contact, of them probing (Experiment 2)
  const hmcl::pf::TStepResult& r;
};

/** A mode of the particle set at a step, as hypotheses.csv records it. */
struct THypothesisRecord
{
  std::size_t k;
  double t;
  std::size_t mode;  ///< 0: the heaviest
  const hmcl::pf::THypothesis& h;
};

/** A run's files in its output directory: per step estimate.tum, stats.csv,
 *  hypotheses.csv and, from the first probing contact, probes.csv; at the end
 *  best_trajectory.tum, odometry.tum and, with ground truth, ground_truth.tum and ate.json. */
class OutputWriter
{
 public:
  /** Opens the per-step files in `outDir` (an existing folder); `flush`: estimate.tum is
   *  flushed at every pose (a live run's estimate is readable while it runs). */
  OutputWriter(const std::string& outDir, bool flush);
  void write(const TStepRecord& s);
  /** Closes the per-step files. */
  void close();
  /** The files of the whole run. */
  static void writeRun(const std::string& outDir, const TLocalizeResult& res);

  /** The columns of stats.csv, hypotheses.csv and probes.csv. */
  static const CsvTable<TStepRecord>& statsColumns();
  static const CsvTable<THypothesisRecord>& hypothesesColumns();
  static const CsvTable<TStepRecord>& probesColumns();

 private:
  std::string m_dir;
  std::unique_ptr<hmcl::eval::TumWriter> m_estimate;
  std::ofstream m_stats, m_hypotheses, m_probes;
};

/** ate.json: the ATE of each trajectory, and with a target the final error and the
 *  target's. */
void writeAteJson(std::ostream& o, const TLocalizeResult& res);

}  // namespace hmcl::localize
