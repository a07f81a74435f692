// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/progress.h>
#include <hmcl/localize/LocalizeRun.h>

#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace hmcl::localize
{
LocalizeRun::LocalizeRun(TParams p) : m_p(std::move(p))
{
  m_p.pipeline.live = !m_p.listen.empty();
  m_p.pipeline.source = m_p.rawlog;
}

LocalizeRun::~LocalizeRun() = default;

void LocalizeRun::checkParams() const
{
  const bool live = !m_p.listen.empty();
  if (live == !m_p.rawlog.empty())
    throw std::runtime_error("give either --rawlog FILE or --listen HOST:PORT");
  if (!live && (!m_p.reply_to.empty() || m_p.idle_exit != 0))
    throw std::runtime_error("--reply-to and --idle-exit are for a live run (--listen)");
  if (!(m_p.idle_exit >= 0)) throw std::runtime_error("--idle-exit must be >= 0 seconds");
}

std::unique_ptr<IStepSource> LocalizeRun::openSource(Pipeline& pipeline, std::ostream& log)
{
  m_live = nullptr;
  if (m_p.listen.empty()) return std::make_unique<RawlogStepSource>(m_p.rawlog, log);
  TLiveOptions lo;
  lo.listen = hmcl::hwdrivers::Endpoint::parse(m_p.listen, "--listen");
  if (!m_p.reply_to.empty())
    lo.reply_to = hmcl::hwdrivers::Endpoint::parse(m_p.reply_to, "--reply-to");
  lo.idle_exit_s = m_p.idle_exit;
  lo.out_dir = m_p.pipeline.out_dir;
  lo.segmentation = pipeline.config().liveInput.segmentation;
  lo.queue_size = pipeline.config().liveInput.queue_size;
  // memory and libtorch's first inferences before the robot's first touchdown
  pipeline.prepare();
  auto source = std::make_unique<LiveStepSource>(lo, log);
  m_live = source.get();
  if (auto* c = pipeline.classifier())
    source->setSignalWork(
        [c](int foot, mrpt::Clock::time_point onset, const std::vector<hmcl::obs::TFTSample>& sig)
        { c->preclassify(foot, onset, sig); });
  return source;
}

std::size_t LocalizeRun::loop(Pipeline& pipeline, IStepSource& source, std::ostream& log,
                              const StepHook& afterStep)
{
  hmcl::common::ProgressLine prog(m_live ? "live" : "localize", source.total(),
                                  m_p.quiet ? std::clog : std::cerr, m_p.quiet ? 1e9 : 1.0);
  RawlogStep step;
  std::size_t k = 0;
  if (!m_p.quiet) source.setWaiting([&]() { prog.update(k, source.status()); });
  try
  {
    while (source.next(step))
    {
      const auto o = pipeline.step(step, k);
      if (afterStep) afterStep(pipeline, step, k, source.total(), o);
      source.stepDone(step, k, o.r);
      ++k;
      if (m_p.quiet) continue;
      std::ostringstream ex;
      ex << std::fixed << std::setprecision(3) << "ESS " << o.r.ess << ", std_xy " << o.r.std_xy
         << " m";
      const std::string st = source.status();
      if (!st.empty()) ex << ", " << st;
      prog.update(k, ex.str());
    }
  }
  catch (...)
  {
    // a live run keeps what it recorded: every file closed and complete before the error is
    // reported (a failure while doing so must not hide the error)
    if (m_live)
    {
      try
      {
        m_live->finish(log);
        if (k > 0) pipeline.finish();
      }
      catch (...)
      {
      }
    }
    throw;
  }
  if (!m_p.quiet) prog.finish();
  return k;
}

TLocalizeResult LocalizeRun::run(std::ostream& log, const StepHook& afterStep)
{
  checkParams();
  Pipeline pipeline(m_p.pipeline, log);
  pipeline.setup();
  const auto source = openSource(pipeline, log);
  const std::size_t steps = loop(pipeline, *source, log, afterStep);
  std::vector<double> latency;
  if (m_live)
  {
    m_live->finish(log);
    latency = m_live->latenciesMs();
  }
  TLocalizeResult res;
  if (steps == 0)
  {
    if (!m_live) throw std::runtime_error("rawlog '" + m_p.rawlog + "' holds no steps");
    log << "No step arrived: nothing localized\n";
  }
  else
    res = pipeline.finish();
  res.latency_ms = std::move(latency);
  return res;
}

}  // namespace hmcl::localize
