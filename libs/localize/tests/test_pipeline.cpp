// SPDX-License-Identifier: BSD-3-Clause
// Pipeline: the ground truth kept out of the filter, the start, --restart-at, a pipeline that
// only observes; TouchdownClassifier: a signal classified ahead of its step gives the step
// the same observation.
#include <gtest/gtest.h>
#include <hmcl/localize/Pipeline.h>
#include <hmcl/localize/TouchdownClassifier.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace
{
const std::string kSrc = HMCL_SOURCE_DIR;
const std::string kExp1 = kSrc + "/rawlogs/exp1_short/run.rawlog";

hmcl::localize::TPipelineParams exp1Params()
{
  hmcl::localize::TPipelineParams p;
  p.config = kSrc + "/config_ini/exp1_hlg.ini";
  p.source = kExp1;
  p.particles = 500;
  return p;
}

/** The pipeline's error at setup() or at its steps 0..n-1 ("" if none). */
std::string errorOf(hmcl::localize::Pipeline& pl, std::vector<hmcl::localize::RawlogStep>& steps,
                    std::size_t n)
{
  try
  {
    pl.setup();
    for (std::size_t k = 0; k < n; ++k) pl.step(steps[k], k);
  }
  catch (const std::exception& e)
  {
    return e.what();
  }
  return {};
}
}  // namespace

TEST(Pipeline, GroundTruthLeavesTheFrameBeforeTheFilter)
{
  auto steps = hmcl::localize::read_rawlog(kExp1);
  const auto truth0 = hmcl::localize::find_pose(*steps[0].sf, "ground_truth")->pose.mean;
  std::ostringstream log;
  hmcl::localize::Pipeline pl(exp1Params(), log);
  pl.setup();
  EXPECT_NE(log.str().find("haptic-localize: config " + exp1Params().config + ", seed 1\n"),
            std::string::npos);
  const auto o = pl.step(steps[0], 0);
  ASSERT_TRUE(o.observed.truth);
  EXPECT_EQ(o.observed.truth->distanceTo(truth0), 0);
  EXPECT_FALSE(hmcl::localize::find_pose(*steps[0].sf, "ground_truth"));
  EXPECT_EQ(o.observed.contacts, 4u);
  EXPECT_LT(o.r.estimate.distanceTo(truth0), 0.3);  // started at the ground truth
  const auto res = pl.finish();
  EXPECT_EQ(res.steps, 1u);
  EXPECT_TRUE(res.has_ground_truth);
  EXPECT_EQ(res.ate.count("estimate@course"), 1u);
}

TEST(Pipeline, RestartAtStartsAgainAtTheStepsGroundTruth)
{
  // a start 1 m off: without a restart the estimate is still off a few steps later
  auto p = exp1Params();
  p.overrides = {"Initialization.offset_x=1.0"};
  auto run = [&](std::vector<int> restarts)
  {
    auto steps = hmcl::localize::read_rawlog(kExp1);
    std::ostringstream log;
    auto q = p;
    q.restarts = std::move(restarts);
    hmcl::localize::Pipeline pl(q, log);
    pl.setup();
    double err = 0;
    for (std::size_t k = 0; k < 6; ++k)
    {
      const auto o = pl.step(steps[k], k);
      err = o.r.estimate.distanceTo(*o.observed.truth);
    }
    return std::make_pair(err, pl.finish());
  };
  const auto [off, plain] = run({});
  const auto [back, restarted] = run({3});
  EXPECT_GT(off, 0.5);
  EXPECT_LT(back, 0.2);
  // X*_K a pose a step across the restart, at the steps' times
  EXPECT_EQ(plain.best.size(), plain.estimate.size());
  ASSERT_EQ(restarted.best.size(), restarted.estimate.size());
  for (std::size_t k = 0; k < restarted.best.size(); ++k)
    EXPECT_EQ(restarted.best[k].t, restarted.estimate[k].t);
  // after it, the restarted filter's: nearer the truth than the plain run's
  const auto xy = [](const hmcl::localize::TLocalizeResult& r)
  {
    const auto &b = r.best.back().pose, &g = r.ground_truth.back().pose;
    return std::hypot(b.x() - g.x(), b.y() - g.y());
  };
  EXPECT_LT(xy(restarted), 0.5 * xy(plain));
}

TEST(Pipeline, RestartAtAStepWithoutGroundTruthIsAnError)
{
  auto steps = hmcl::localize::read_rawlog(kExp1);
  steps[4].sf->eraseByLabel("ground_truth");
  auto p = exp1Params();
  p.restarts = {4};
  std::ostringstream log;
  hmcl::localize::Pipeline pl(p, log);
  EXPECT_EQ(errorOf(pl, steps, 6), "--restart-at: step 4 has no ground truth to restart at");
}

TEST(Pipeline, StartErrorsNameTheirInputs)
{
  auto steps = hmcl::localize::read_rawlog(kExp1);
  steps[0].sf->eraseByLabel("ground_truth");
  std::ostringstream log;
  {
    hmcl::localize::Pipeline pl(exp1Params(), log);
    const auto e = errorOf(pl, steps, 1);
    EXPECT_NE(e.find("section [Initialization]: from_ground_truth=true but step 0 of '" + kExp1 +
                     "' has no ground_truth pose; give x, y, z, yaw_deg or --initial-pose"),
              std::string::npos)
        << e;
  }
  {
    auto p = exp1Params();
    p.initial_pose = "1 2";
    hmcl::localize::Pipeline pl(p, log);
    EXPECT_NE(errorOf(pl, steps, 1).find("--initial-pose: '1 2'"), std::string::npos);
  }
  {
    auto p = exp1Params();
    p.bursts = {3};
    p.overrides = {"Recovery.enabled=false"};
    hmcl::localize::Pipeline pl(p, log);
    EXPECT_NE(errorOf(pl, steps, 1).find("--burst-at: recovery is off"), std::string::npos);
  }
  {
    // a given pose is the start as given: [Initialization]'s offsets are not applied
    auto p = exp1Params();
    p.initial_pose = "-2.5 0 0.45 0 0 0";
    p.overrides = {"Initialization.offset_x=1.0"};
    hmcl::localize::Pipeline pl(p, log);
    pl.setup();
    const auto o = pl.step(steps[0], 0);
    EXPECT_LT(std::hypot(o.r.estimate.x() + 2.5, o.r.estimate.y()), 0.2);
  }
}

TEST(Pipeline, ObservingOnlyNeedsNoFilterSections)
{
  // a maps-only ini (the one haptic-simulate writes beside a rawlog): classifier and ground
  // truth, no filter
  auto steps = hmcl::localize::read_rawlog(kExp1);
  hmcl::localize::TPipelineParams p;
  p.config = kSrc + "/maps/exp1/survey/map_elevation.ini";
  p.program = "haptic-viewer";
  p.filter = false;
  std::ostringstream log;
  hmcl::localize::Pipeline pl(p, log);
  pl.setup();
  EXPECT_NE(log.str().find("haptic-viewer: config " + p.config + "\n"), std::string::npos);
  ASSERT_TRUE(pl.maps());
  const auto o = pl.observe(steps[0], 0);
  EXPECT_TRUE(o.truth);
  EXPECT_FALSE(hmcl::localize::find_pose(*steps[0].sf, "ground_truth"));
  EXPECT_THROW(pl.step(steps[1], 1), std::logic_error);
}

TEST(TouchdownClassifier, ASignalClassifiedAheadGivesTheSameObservation)
{
  auto steps = hmcl::localize::read_rawlog(kSrc + "/rawlogs/exp3_short/run.rawlog");
  hmcl::localize::TClassifierOptions o;
  o.model = kSrc + "/models/terrain_small/model.pt";
  hmcl::localize::TouchdownClassifier c(o, "test.ini");
  // as on the robot: the signal of an earlier touchdown, riding on this step
  auto& s = steps[10];
  auto fc = s.sf->getObservationByClass<hmcl::obs::CObservationFootContacts>();
  ASSERT_TRUE(fc);
  ASSERT_FALSE(fc->touchdownSignal.empty());
  fc->signalFoot = fc->touchdownFoot;
  fc->signalPosition = fc->feet[std::size_t(fc->touchdownFoot)].position;
  fc->signalOnset = fc->timestamp;
  const mrpt::obs::CSensoryFrame copy = *s.sf;
  mrpt::obs::CSensoryFrame now = copy, ahead = copy;
  c.classify(now);
  EXPECT_EQ(c.counts().classified, 1u);
  c.preclassify(fc->signalFoot, fc->signalOnset, fc->touchdownSignal);
  c.classify(ahead);
  EXPECT_EQ(c.counts().classified, 2u);
  EXPECT_EQ(c.counts().classifiedAhead, 1u);
  const auto a = now.getObservationByClass<hmcl::obs::CObservationTerrainClass>();
  const auto b = ahead.getObservationByClass<hmcl::obs::CObservationTerrainClass>();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->probabilities, b->probabilities);
  EXPECT_EQ(a->classNames, c.classes());
  // one class observation per frame: the rawlog's own is replaced
  std::size_t n = 0;
  for (const auto& obs : ahead)
    n += bool(std::dynamic_pointer_cast<hmcl::obs::CObservationTerrainClass>(obs));
  EXPECT_EQ(n, 1u);
}

TEST(TouchdownClassifier, AMissingModelIsNamedWithTheIniKey)
{
  hmcl::localize::TClassifierOptions o;
  o.model = "/nonexistent/model.pt";
  try
  {
    hmcl::localize::TouchdownClassifier c(o, "my.ini");
    ADD_FAILURE();
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("file my.ini, section [TerrainClassifier], key 'model': "),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("/nonexistent/model.pt"), std::string::npos) << e.what();
  }
}
