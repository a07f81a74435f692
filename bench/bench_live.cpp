// SPDX-License-Identifier: BSD-3-Clause
// The live localizer's latency: from the datagram that completes a touchdown (the STATE
// after which the segmentation emits the step) to the POSE datagram sent, through the whole
// live path of haptic-localize --listen in this process (UDP on localhost, the receiver
// thread, segmentation, the classifier, the filter, POSE, estimate.tum and received.rawlog
// written and flushed). The robot is the committed rawlogs/exp3_short run streamed by the
// robot emulator's sender at 10x real time (a touchdown every ~31 ms).
//   live/HLGC/<particles>: config_ini/exp3_hlgc.ini with the committed classifier; the
//   localizer on one core ([Execution] threads = 1, [TerrainClassifier] threads = 1; the
//   receiver and the sender threads beside it); counters p50_ms, p99_ms, max_ms, steps.
//   build/bin/hmcl-bench --benchmark_filter=live
#include <benchmark/benchmark.h>
#include <hmcl/apps/emulator.h>
#include <hmcl/localize/LocalizeRun.h>
#include <mrpt/system/filesystem.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

namespace
{
using hmcl::localize::percentile;

void liveLatency(benchmark::State& st)
{
  const int particles = int(st.range(0));
  const std::string src = HMCL_SOURCE_DIR;
  static const auto steps = hmcl::apps::emulated_steps(src + "/rawlogs/exp3_short/run.rawlog");
  for (auto _ : st)
  {
    // a free port: bind to 0, read it, let it go (the localizer binds it next)
    uint16_t port = 0;
    {
      auto probe = hmcl::hwdrivers::UdpSocket::bind({"127.0.0.1", 0});
      port = probe.localPort();
    }
    hmcl::localize::LocalizeRun::TParams p;
    p.pipeline.config = src + "/config_ini/exp3_hlgc.ini";
    p.listen = "127.0.0.1:" + std::to_string(port);
    p.pipeline.out_dir = mrpt::system::getTempFileName() + "_live";
    p.pipeline.particles = particles;
    p.pipeline.threads = 1;
    p.pipeline.overrides = {"TerrainClassifier.threads=1"};
    p.idle_exit = 1.0;
    p.quiet = true;
    std::thread robot(
        [&]()
        {
          // after the localizer's set-up (maps, classifier warm-up) has bound the port
          std::this_thread::sleep_for(std::chrono::seconds(4));
          hmcl::hwdrivers::StateStreamGenerator gen(steps, hmcl::hwdrivers::TStreamOptions{});
          hmcl::apps::TEmulatorPlan plan;
          plan.rate_factor = 10;
          hmcl::apps::emulate_stream(gen, {"127.0.0.1", port}, plan);
        });
    std::ostringstream log;
    hmcl::localize::TLocalizeResult res;
    try
    {
      res = hmcl::localize::LocalizeRun(p).run(log);
    }
    catch (const std::exception& e)
    {
      robot.join();
      st.SkipWithError(e.what());
      break;
    }
    robot.join();
    st.counters["steps"] = double(res.latency_ms.size());
    st.counters["p50_ms"] = percentile(res.latency_ms, 0.5);
    st.counters["p99_ms"] = percentile(res.latency_ms, 0.99);
    st.counters["max_ms"] = percentile(res.latency_ms, 1.0);
    if (res.latency_ms.size() + 5 < steps.size())
      st.SkipWithError("steps were lost: the stream started before the localizer listened?");
  }
}
}  // namespace

BENCHMARK(liveLatency)
    ->Name("live/HLGC")
    ->Arg(2000)
    ->Arg(20000)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();
