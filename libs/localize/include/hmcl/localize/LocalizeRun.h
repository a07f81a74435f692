// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/localize/Pipeline.h>
#include <hmcl/localize/step_source.h>

#include <cstddef>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>

namespace hmcl::localize
{
/** haptic-localize's run: the pipeline over the steps of a rawlog or, with `listen`, of the
 *  live robot (step_source.h). One step loop whatever the source: a replay and a live run
 *  differ only in where the steps come from and how fast. */
class LocalizeRun
{
 public:
  struct TParams
  {
    TPipelineParams pipeline;  ///< its `source` and `live` are set from the fields below
    std::string rawlog;        ///< the steps' rawlog, or empty with `listen`
    /** Live input: listen on HOST:PORT, send POSE to reply_to (optional), end after
     *  idle_exit [s] without a datagram (0: at SIGINT / SIGTERM). */
    std::string listen, reply_to;
    double idle_exit = 0;
    bool quiet = false;  ///< no progress line
  };
  /** Called after the pipeline has run step k of `total` (0: open-ended), before the source
   *  answers it. */
  using StepHook = std::function<void(const Pipeline&, const RawlogStep&, std::size_t k,
                                      std::size_t total, const TStepOutcome&)>;

  explicit LocalizeRun(TParams p);
  ~LocalizeRun();
  /** Runs and writes the outputs into the pipeline's out_dir; throws on bad input. A live
   *  run that fails keeps what it recorded: every file closed and complete. No step on a
   *  live run: an empty result (steps = 0). */
  TLocalizeResult run(std::ostream& log, const StepHook& afterStep = {});

 private:
  void checkParams() const;
  std::unique_ptr<IStepSource> openSource(Pipeline& pipeline, std::ostream& log);
  std::size_t loop(Pipeline& pipeline, IStepSource& source, std::ostream& log,
                   const StepHook& afterStep);

  TParams m_p;
  LiveStepSource* m_live = nullptr;  ///< the source of a live run
};

}  // namespace hmcl::localize
