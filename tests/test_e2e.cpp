// SPDX-License-Identifier: BSD-3-Clause
// End-to-end tests: the programs on the committed rawlogs and on bad input.
#include <gtest/gtest.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/obs/registration.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "e2e_util.h"

namespace
{
using hmcl::e2e::kBin;
using hmcl::e2e::kSrc;
using hmcl::e2e::run;
using hmcl::e2e::RunResult;
using hmcl::e2e::tmpDir;
const std::string kRawlog = kSrc + "/rawlogs/exp1_short/run.rawlog";
const std::string kIni = kSrc + "/config_ini/exp1_hlg.ini";

double ateOf(const std::string& out, const std::string& name)
{
  std::smatch m;
  const std::regex re("\\s" + name + "\\s+ATE ([0-9.]+)");
  if (!std::regex_search(out, m, re)) return -1;
  return std::stod(m[1]);
}

/** The rawlog's bytes, uncompressed. */
std::string rawBytes(const std::string& file)
{
  mrpt::io::CFileGZInputStream in(file);
  std::string s;
  char buf[65536];
  for (;;)
  {
    const auto n = in.Read(buf, sizeof(buf));
    if (n == 0) break;
    s.append(buf, n);
  }
  return s;
}

void writeBytes(const std::string& file, const std::string& bytes)
{
  std::ofstream f(file, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

/** A file's bytes ("" if it cannot be read). */
std::string fileBytes(const std::string& file)
{
  return hmcl::e2e::readFile(file);
}

/** Copies `ini` to DIR/bad.ini with `pattern` replaced, returns the new path. */
std::string editedIni(const std::string& ini, const std::string& pattern, const std::string& repl,
                      const std::string& dir)
{
  writeBytes(dir + "/bad.ini", std::regex_replace(fileBytes(ini), std::regex(pattern), repl));
  return dir + "/bad.ini";
}
/** Each file `out`/f is written and equal, byte for byte, to the committed `dir`/f. */
void expectCommittedFiles(const std::string& out, const std::string& dir,
                          std::initializer_list<const char*> files)
{
  for (const char* f : files)
  {
    const auto written = fileBytes(out + "/" + f);
    EXPECT_FALSE(written.empty()) << f;
    EXPECT_TRUE(written == fileBytes(kSrc + "/" + dir + "/" + f)) << dir << "/" << f << " is stale";
  }
}

}  // namespace

TEST(HapticLocalize, HlgHalvesOdometryErrorOnCommittedRawlog)
{
  const auto out = tmpDir("loc");
  const auto r = run(kBin + "/haptic-localize --config " + kIni + " --rawlog " + kRawlog +
                     " --out-dir " + out + " --seed 1 --particles 1000 -q");
  ASSERT_EQ(r.code, 0) << r.out;
  const double est = ateOf(r.out, "estimate"), odo = ateOf(r.out, "odometry");
  ASSERT_GT(est, 0) << r.out;
  ASSERT_GT(odo, 0) << r.out;
  EXPECT_LT(est, 0.5 * odo) << r.out;
  for (const char* f : {"estimate.tum", "best_trajectory.tum", "odometry.tum", "ground_truth.tum",
                        "stats.csv", "ate.json"})
    EXPECT_TRUE(mrpt::system::fileExists(out + "/" + f)) << f;
}

TEST(HapticLocalize, SameSeedSameOutput)
{
  const auto a = tmpDir("a"), b = tmpDir("b");
  for (const auto& d : {a, b})
    ASSERT_EQ(run(kBin + "/haptic-localize --config " + kIni + " --rawlog " + kRawlog +
                  " --out-dir " + d + " --seed 7 --particles 300 -q")
                  .code,
              0);
  const auto ea = fileBytes(a + "/estimate.tum");
  EXPECT_FALSE(ea.empty());
  EXPECT_EQ(ea, fileBytes(b + "/estimate.tum"));
}

TEST(HapticLocalize, TruncatedRawlogIsAnErrorNamingTheFile)
{
  const auto bytes = rawBytes(kRawlog);
  const std::string f = tmpDir("trunc") + "/truncated.rawlog";
  writeBytes(f, bytes.substr(0, bytes.size() * 6 / 10));
  const auto r = run(kBin + "/haptic-localize --config " + kIni + " --rawlog " + f + " --out-dir " +
                     tmpDir("o") + " -q");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("truncated.rawlog"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("truncated or corrupt"), std::string::npos) << r.out;
}

TEST(HapticLocalize, UnknownObjectClassIsAnError)
{
  auto bytes = rawBytes(kRawlog);
  const std::string from = "hmcl::obs::CObservationFootContacts";
  const auto pos = bytes.find(from);
  ASSERT_NE(pos, std::string::npos);
  bytes.replace(pos, from.size(), "hmcl::obs::CObservationFootContactX");
  const std::string f = tmpDir("unk") + "/unknown.rawlog";
  writeBytes(f, bytes);
  const auto r = run(kBin + "/haptic-localize --config " + kIni + " --rawlog " + f + " --out-dir " +
                     tmpDir("o") + " -q");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("unknown object class"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("CObservationFootContactX"), std::string::npos) << r.out;
}

TEST(HapticLocalize, MissingMapFileIsAnError)
{
  const auto ini = editedIni(kIni, "file\\s*=.*", "file = missing.png", tmpDir("ini"));
  const auto r = run(kBin + "/haptic-localize --config " + ini + " --rawlog " + kRawlog +
                     " --out-dir " + tmpDir("o") + " -q");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("missing.png"), std::string::npos) << r.out;
}

TEST(HapticLocalize, MisspeltIniKeyIsAnError)
{
  const auto ini = editedIni(kIni, "zonly_xy_std", "zonly_xy_sdt", tmpDir("ini2"));
  const auto r = run(kBin + "/haptic-localize --config " + ini + " --rawlog " + kRawlog +
                     " --out-dir " + tmpDir("o") + " -q");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("unknown key 'zonly_xy_sdt'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[Estimate]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("did you mean 'zonly_xy_std'"), std::string::npos) << r.out;
}

TEST(HapticLocalize, MissingRawlogIsAnError)
{
  const auto r = run(kBin + "/haptic-localize --config " + kIni + " --rawlog /nonexistent.rawlog" +
                     " --out-dir " + tmpDir("o") + " -q");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("/nonexistent.rawlog"), std::string::npos) << r.out;
}

TEST(RawlogEdit, MrptToolReadsEveryObjectWithOurPlugin)
{
  // rawlog-edit exits 0 even when it stops early: count the objects it reports.
  if (run("command -v rawlog-edit").code != 0)
    GTEST_SKIP() << "rawlog-edit (mrpt-apps) not installed";
  const auto steps = hmcl::localize::read_rawlog(kRawlog);
  const auto r = run(hmcl::e2e::kMrptTool + "rawlog-edit -p " + std::string(HMCL_LIB_DIR) +
                     "/libhmcl_obs.so --info -i " + kRawlog);
  ASSERT_EQ(r.code, 0) << r.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("Overall number of objects\\s*:\\s*([0-9]+)")))
      << r.out;
  EXPECT_EQ(std::stoul(m[1]), 2 * steps.size()) << r.out;  // one action + one frame per step
  EXPECT_EQ(r.out.find("not registered"), std::string::npos) << r.out;
}

TEST(HapticSimulate, WritesOutputsAndTheCommittedSurveyMap)
{
  const auto out = tmpDir("sim");
  const auto r = run(kBin + "/haptic-simulate --config " + kSrc +
                     "/config_ini/exp1_sim.ini --trial 1 --seed 3 --distance 3 --out-dir " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* f :
       {"run.rawlog", "ground_truth.tum", "odometry.tum", "map_elevation.png", "map_elevation.ini"})
    EXPECT_TRUE(mrpt::system::fileExists(out + "/" + f)) << f;
  // The committed survey (maps/exp1/survey) is what the simulator writes: not stale.
  const auto written = fileBytes(out + "/map_elevation.png");
  EXPECT_FALSE(written.empty());
  EXPECT_TRUE(written == fileBytes(kSrc + "/maps/exp1/survey/map_elevation.png"))
      << "maps/exp1/survey is stale: regenerate it (doc/simulator.md)";
}

TEST(HapticSimulate, BadCourseFileIsAnErrorWithLine)
{
  const std::string dir = tmpDir("course");
  writeBytes(dir + "/c.txt", "bounds 0 1 0 1\nramp 0 1 0\n");
  const auto ini =
      editedIni(kSrc + "/config_ini/exp1_sim.ini", "course_file = .*", "course_file = c.txt", dir);
  const auto r = run(kBin + "/haptic-simulate --config " + ini + " --out-dir " + dir + "/o");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("c.txt:2"), std::string::npos) << r.out;
}

TEST(HapticEval, AteOfAHandComputedPair)
{
  // ground truth along x; the estimate 0.3 m above at t = 0, 0.4 m aside at t = 1, turned
  // 90 deg at t = 2, and one pose at t = 3.5 with no ground truth within 0.05 s
  const auto d = tmpDir("eval_hand");
  writeBytes(d + "/gt.tum",
             "# t x y z qx qy qz qw\n0 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n2 2 0 0 0 0 0 1\n"
             "3 3 0 0 0 0 0 1\n");
  writeBytes(d + "/est.tum",
             "0 0 0 0.3 0 0 0 1\n1 1 0.4 0 0 0 0 1\n2 2 0 0 0 0 0.7071067811865476 "
             "0.7071067811865476\n3.5 3 0 0 0 0 0 1\n");
  const auto r =
      run(kBin + "/haptic-eval --gt " + d + "/gt.tum --est " + d + "/est.tum --label hand");
  ASSERT_EQ(r.code, 0) << r.out;
  std::smatch m;
  const std::regex row(
      "hand\\s+([0-9.]+)\\s+([0-9.]+)\\s+([0-9.]+)\\s+([0-9.]+)\\s+([0-9.]+)"
      "\\s+([0-9.]+)\\s+([0-9]+)");
  ASSERT_TRUE(std::regex_search(r.out, m, row)) << r.out;
  // mean of |(0, 0, 0.3)|, |(0, 0.4, 0)|, 0: 0.7 / 3; per axis 0, 0.4 / 3, 0.3 / 3; yaw 90 / 3
  EXPECT_NEAR(std::stod(m[1]), 0.7 / 3, 1e-3);
  EXPECT_NEAR(std::stod(m[2]), 0.0, 1e-3);
  EXPECT_NEAR(std::stod(m[3]), 0.4 / 3, 1e-3);
  EXPECT_NEAR(std::stod(m[4]), 0.1, 1e-3);
  EXPECT_NEAR(std::stod(m[5]), 30.0, 1e-3);
  EXPECT_NEAR(std::stod(m[6]), 0.4, 1e-3);
  EXPECT_EQ(m[7], "3");
}

TEST(Outputs, EveryCsvHasAsManyFieldsPerRowAsItsHeader)
{
  const auto d = tmpDir("csv");
  // the dataset's index and samples (stats.csv and probes.csv: Exp2ProbingFindsTheButton,
  // latency.csv: the live tests)
  const auto ds = run(kBin + "/haptic-simulate --dataset 12 --seed 2 --materials " + kSrc +
                      "/config_ini/materials.ini --out-dir " + d + "/ds");
  ASSERT_EQ(ds.code, 0) << ds.out;
  std::vector<std::string> files = {d + "/ds/index.csv", d + "/ds/samples/000000.csv",
                                    d + "/ds/samples/000011.csv"};
  for (const auto& f : files)
  {
    ASSERT_TRUE(mrpt::system::fileExists(f)) << f;
    EXPECT_EQ(hmcl::e2e::csvShapeError(f), "");
  }
  // and the check can fail
  writeBytes(d + "/bad.csv", "a,b,c\n1,2,3\n1,2\n");
  EXPECT_NE(hmcl::e2e::csvShapeError(d + "/bad.csv"), "");
}

TEST(HapticLocalize, GroundTruthBeyondStepZeroChangesNothing)
{
  // the filter never sees the ground truth: a rawlog with it only at step 0 (for the
  // initial pose) gives the same estimate byte for byte
  const auto d = tmpDir("gt0");
  auto steps = hmcl::localize::read_rawlog(kRawlog);
  {
    mrpt::io::CFileGZOutputStream out(d + "/gt0.rawlog");
    auto arch = mrpt::serialization::archiveFrom(out);
    for (std::size_t k = 0; k < steps.size(); ++k)
    {
      if (k > 0) steps[k].sf->eraseByLabel("ground_truth");
      arch << *steps[k].acts << *steps[k].sf;
    }
  }
  const auto a = run(kBin + "/haptic-localize --config " + kIni + " --rawlog " + kRawlog +
                     " --out-dir " + d + "/full -q");
  const auto b = run(kBin + "/haptic-localize --config " + kIni + " --rawlog " + d +
                     "/gt0.rawlog --out-dir " + d + "/gt0 -q");
  ASSERT_EQ(a.code, 0) << a.out;
  ASSERT_EQ(b.code, 0) << b.out;
  const std::string est = fileBytes(d + "/full/estimate.tum");
  EXPECT_GT(est.size(), 1000u);
  EXPECT_EQ(est, fileBytes(d + "/gt0/estimate.tum"));
  EXPECT_EQ(fileBytes(d + "/full/stats.csv"), fileBytes(d + "/gt0/stats.csv"));
}

TEST(HapticLocalize, InitialPoseGivenAsTheFirstGroundTruthGivesTheSameEstimate)
{
  const auto d = tmpDir("initpose");
  const auto steps = hmcl::localize::read_rawlog(kRawlog);
  const auto gt = hmcl::localize::find_pose(*steps.front().sf, "ground_truth");
  ASSERT_TRUE(gt);
  const auto& p = gt->pose.mean;
  char pose[256];
  std::snprintf(pose, sizeof pose, "%.17g %.17g %.17g %.17g %.17g %.17g", p.x(), p.y(), p.z(),
                p.yaw() * 180 / M_PI, p.pitch() * 180 / M_PI, p.roll() * 180 / M_PI);
  const auto a = run(kBin + "/haptic-localize --config " + kIni + " --rawlog " + kRawlog +
                     " --out-dir " + d + "/gt -q");
  const auto b = run(kBin + "/haptic-localize --config " + kIni + " --rawlog " + kRawlog +
                     " --set Initialization.from_ground_truth=false --initial-pose \"" + pose +
                     "\" --out-dir " + d + "/given -q");
  ASSERT_EQ(a.code, 0) << a.out;
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_EQ(fileBytes(d + "/gt/estimate.tum"), fileBytes(d + "/given/estimate.tum"));
  // a malformed pose is refused
  const auto c = run(kBin + "/haptic-localize --config " + kIni + " --rawlog " + kRawlog +
                     " --initial-pose \"1 2 3\" --out-dir " + d + "/bad -q");
  EXPECT_NE(c.code, 0);
  EXPECT_NE(c.out.find("x y z yaw pitch roll"), std::string::npos) << c.out;
}

TEST(HapticSimulate, PresetRealisticIsTheIniAsItIsIdealRemovesTheErrors)
{
  const auto d = tmpDir("presets");
  for (const char* exp : {"exp1_sim.ini --trial 1 --distance 3", "exp2_sim.ini"})
  {
    const std::string base = kBin + "/haptic-simulate --config " + kSrc + "/config_ini/" + exp +
                             " --seed 4 --out-dir " + d;
    const auto a = run(base + "/plain");
    const auto b = run(base + "/ideal --preset ideal");
    const auto c = run(base + "/real --preset realistic");
    ASSERT_EQ(a.code, 0) << a.out;
    ASSERT_EQ(b.code, 0) << b.out;
    ASSERT_EQ(c.code, 0) << c.out;
    EXPECT_EQ(rawBytes(d + "/plain/run.rawlog"), rawBytes(d + "/real/run.rawlog")) << exp;
    EXPECT_NE(rawBytes(d + "/plain/run.rawlog"), rawBytes(d + "/ideal/run.rawlog")) << exp;
    // the recorded ground truth carries motion-capture noise, the ideal one none
    EXPECT_NE(fileBytes(d + "/plain/ground_truth.tum"), fileBytes(d + "/ideal/ground_truth.tum"));
  }
  const auto bad = run(kBin + "/haptic-simulate --config " + kSrc +
                       "/config_ini/exp1_sim.ini --preset nope --out-dir " + d + "/bad");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("presets/nope.ini"), std::string::npos) << bad.out;
}

TEST(HapticEval, PrintsTableAndWritesPlots)
{
  const auto out = tmpDir("eval");
  const std::string d = kSrc + "/rawlogs/exp1_short/";
  const auto r =
      run(kBin + "/haptic-eval --gt " + d + "ground_truth.tum --est " + d +
          "odometry.tum --label odometry --region -0.2,4.4,-0.9,0.9 --plot-prefix " + out + "/p");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("odometry"), std::string::npos);
  for (const char* f : {"p_xyz_yaw.png", "p_top.png", "p_error.png"})
    EXPECT_TRUE(mrpt::system::fileExists(out + "/" + f)) << f;
}

TEST(HapticLocalize, Exp2ProbingFindsTheButton)
{
  const auto out = tmpDir("exp2");
  const auto r =
      run(kBin + "/haptic-localize --config " + kSrc + "/config_ini/exp2_probing3d.ini --rawlog " +
          kSrc + "/rawlogs/exp2/run.rawlog --out-dir " + out + " --seed 1 -q --snapshots 0,-1");
  ASSERT_EQ(r.code, 0) << r.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("\\(norm ([0-9.]+)\\)"))) << r.out;
  EXPECT_LE(std::stod(m[1]), 0.05) << r.out;  // issue 5: final error <= 5 cm
  for (const char* csv : {"/stats.csv", "/probes.csv"})
    EXPECT_EQ(hmcl::e2e::csvShapeError(out + csv), "");
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("reached at ([0-9.]+) m"))) << r.out;
  EXPECT_LE(std::stod(m[1]), 0.05) << r.out;  // the press lands within 5 cm of the button
  EXPECT_TRUE(mrpt::system::fileExists(out + "/snapshot_0.png"));
  // The spread in y collapses only when the side probe touches the obstacle.
  std::ifstream f(out + "/probes.csv");
  std::string line, last;
  std::getline(f, line);
  double firstStdY = -1, lastStdY = -1;
  while (std::getline(f, line))
  {
    std::vector<std::string> c;
    std::stringstream ls(line);
    for (std::string v; std::getline(ls, v, ',');) c.push_back(v);
    ASSERT_EQ(c.size(), 7u) << line;
    if (firstStdY < 0) firstStdY = std::stod(c[4]);
    lastStdY = std::stod(c[4]);
  }
  EXPECT_GT(firstStdY, 0.10);
  EXPECT_LT(lastStdY, 0.05);
}

TEST(HapticMapgen, SurveyPlyIntoMapsThatHapticLocalizeTakes)
{
  // the simulator's laser scan of the class course, gridded with the course's materials
  const auto d = tmpDir("mapgen");
  const auto sim =
      run(kBin + "/haptic-simulate --config " + kSrc +
          "/config_ini/exp3_sim.ini --trial 9 --seed 42 --survey-ply --out-dir " + d + "/sim");
  ASSERT_EQ(sim.code, 0) << sim.out;
  const std::string gen = kBin + "/haptic-mapgen --cloud " + d + "/sim/survey.ply";
  const auto m = run(gen + " --classes " + kSrc + "/maps/exp3/course.txt --bounds " +
                     "-0.5,7.5,-0.5,4.0 --kind class,cloud --out-dir " + d + "/maps");
  ASSERT_EQ(m.code, 0) << m.out;
  std::smatch g;
  ASSERT_TRUE(
      std::regex_search(m.out, g, std::regex("Grid 401 x 226 cells at 0.02 m: ([0-9]+) surveyed")))
      << m.out;
  EXPECT_GT(std::stoi(g[1]), 80000) << m.out;  // of 90626: the rest are shadows, filled
  for (const char* f :
       {"map_class.png", "map_class_classes.png", "map_class.ini", "map_cloud.ply", "maps.ini"})
    EXPECT_TRUE(mrpt::system::fileExists(d + "/maps/" + f)) << f;
  // haptic-localize reads the whole maps.ini (Mc and M3) and localizes the run on it
  const auto loc =
      run(kBin + "/haptic-localize -q --config " + kSrc + "/config_ini/exp3_hlg.ini --maps-ini " +
          d + "/maps/maps.ini --rawlog " + d + "/sim/run.rawlog --out-dir " + d + "/loc");
  ASSERT_EQ(loc.code, 0) << loc.out;
  const double ate = ateOf(loc.out, "estimate");
  EXPECT_GT(ate, 0) << loc.out;
  EXPECT_LT(ate, 0.25) << loc.out;
  // the class layer from a label image (the one just written): the same class PNG; and the
  // binary tiled maps, which localize the run as the PNG maps do (to the height quantum)
  const auto li = run(gen + " --classes " + kSrc + "/maps/exp3/course.txt --bounds " +
                      "-0.5,7.5,-0.5,4.0 --class-image " + d + "/maps/map_class_classes.png " +
                      "--out-dir " + d + "/labels");
  ASSERT_EQ(li.code, 0) << li.out;
  EXPECT_EQ(hmcl::e2e::readFile(d + "/labels/map_class_classes.png"),
            hmcl::e2e::readFile(d + "/maps/map_class_classes.png"));
  const auto hm = run(gen + " --classes " + kSrc + "/maps/exp3/course.txt --bounds " +
                      "-0.5,7.5,-0.5,4.0 --format hmap --out-dir " + d + "/hmap");
  ASSERT_EQ(hm.code, 0) << hm.out;
  EXPECT_TRUE(mrpt::system::fileExists(d + "/hmap/map_class.hmap")) << hm.out;
  const auto loch =
      run(kBin + "/haptic-localize -q --config " + kSrc + "/config_ini/exp3_hlg.ini --maps-ini " +
          d + "/hmap/maps.ini --rawlog " + d + "/sim/run.rawlog --out-dir " + d + "/loch");
  ASSERT_EQ(loch.code, 0) << loch.out;
  EXPECT_NEAR(ateOf(loch.out, "estimate"), ate, 0.25 * ate) << loch.out;
  // bad input is named
  for (const auto& [args, part] : std::vector<std::pair<std::string, std::string>>{
           {" --kind class", "--kind class needs --classes"},
           {" --kind elevation,class --classes x", "elevation or class, not both"},
           {" --kind mesh", "unknown map kind 'mesh'"},
           {" --bounds 1,0,0,1", "--bounds needs"},
           {" --bounds 0,1,0,x", "'x' is not a number"},
           {" --resolution -1", "--resolution"},
           {" --class-image x.png", "--class-image needs --classes"},
           {" --format tiff", "'tiff' is not png or hmap"}})
  {
    const auto r = run(gen + args + " --out-dir " + d + "/bad");
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.out.find(part), std::string::npos) << args << ": " << r.out;
  }
  const auto noFile =
      run(kBin + "/haptic-mapgen --cloud " + d + "/none.ply --out-dir " + d + "/bad");
  EXPECT_NE(noFile.code, 0);
  EXPECT_NE(noFile.out.find("none.ply"), std::string::npos) << noFile.out;
}

TEST(HapticSimulate, Exp2WritesTheCommittedRoomSurvey)
{
  const auto out = tmpDir("sim2");
  const auto r = run(kBin + "/haptic-simulate --config " + kSrc +
                     "/config_ini/exp2_sim.ini --seed 2 --out-dir " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  expectCommittedFiles(out, "maps/exp2", {"map_room.txt", "map_elevation.png"});
}

TEST(HapticLocalize, Exp3ClassesBeatGeometry)
{
  // 40 m of the class course by the default (realistic) robot, the committed network
  // classifying every touchdown. Over 20 m both filters are still in their first lap's
  // transient and the order of HL-G and HL-GC varies with the seed; over two laps HL-GC is
  // 5-40 % better on every seed tried (42, 1-5). The paper's 14 % is checked on the full
  // trials by scripts/demo.sh (doc/results.md).
  const auto sim = tmpDir("e3sim");
  const auto s = run(kBin + "/haptic-simulate --config " + kSrc +
                     "/config_ini/exp3_sim.ini --trial 9 --distance 40 --seed 42 --out-dir " + sim);
  ASSERT_EQ(s.code, 0) << s.out;
  const std::string rawlog = sim + "/run.rawlog";
  const auto outG = tmpDir("e3g"), outGC = tmpDir("e3gc");
  const auto g = run(kBin + "/haptic-localize -q --config " + kSrc +
                     "/config_ini/exp3_hlg.ini --rawlog " + rawlog + " --out-dir " + outG);
  ASSERT_EQ(g.code, 0) << g.out;
  const auto gc = run(kBin + "/haptic-localize -q --config " + kSrc +
                      "/config_ini/exp3_hlgc.ini --rawlog " + rawlog + " --out-dir " + outGC);
  ASSERT_EQ(gc.code, 0) << gc.out;
  const double ateG = ateOf(g.out, "estimate"), ateGC = ateOf(gc.out, "estimate");
  ASSERT_GT(ateG, 0) << g.out;
  ASSERT_GT(ateGC, 0) << gc.out;
  EXPECT_LT(ateGC, ateG) << "HL-GC " << ateGC << " m vs HL-G " << ateG << " m";
  // the network ran on the touchdowns and mostly agrees with the map under the true foot
  std::smatch m;
  ASSERT_TRUE(std::regex_search(gc.out, m, std::regex("Terrain classifier: ([0-9]+) touchdowns")))
      << gc.out;
  EXPECT_GT(std::stoi(m[1]), 100);
  ASSERT_TRUE(
      std::regex_search(gc.out, m, std::regex("true foot: [0-9]+ of [0-9]+ \\(([0-9.]+) %")))
      << gc.out;
  EXPECT_GT(std::stod(m[1]), 70.0);
}

TEST(HapticLocalize, Exp3BadModelPathIsNamed)
{
  const auto out = tmpDir("e3bad");
  const auto r =
      run(kBin + "/haptic-localize -q --config " + kSrc + "/config_ini/exp3_hlgc.ini --rawlog " +
          kSrc + "/rawlogs/exp3_short/run.rawlog --out-dir " + out +
          " --set TerrainClassifier.model=/nonexistent/model.pt");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("[TerrainClassifier]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/nonexistent/model.pt"), std::string::npos) << r.out;
}

TEST(HapticSimulate, Exp3WritesTheCommittedClassMap)
{
  const auto out = tmpDir("sim3");
  const auto r = run(kBin + "/haptic-simulate --config " + kSrc +
                     "/config_ini/exp3_sim.ini --trial 9 --seed 3 --distance 0.5 --out-dir " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  expectCommittedFiles(out, "maps/exp3", {"map_class.png", "map_class_classes.png"});
}

TEST(TerrainTrain, FoldsInParallelProcessesGiveTheSameResult)
{
  const auto ds = tmpDir("ttds"), one = tmpDir("tt1"), two = tmpDir("tt2");
  auto r = run(kBin + "/haptic-simulate --dataset 64 --seed 3 --out-dir " + ds + " --materials " +
               kSrc + "/config_ini/materials.ini");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string train =
      kBin + "/terrain-train --config " + kSrc + "/config_ini/terrain_small.ini --dataset " + ds +
      " --folds 2 --max-epochs 2 --seed 1 --set Training.batch_size=16 --set Training.threads=1";
  r = run(train + " --jobs 1 --out-dir " + one);
  ASSERT_EQ(r.code, 0) << r.out;
  r = run(train + " --jobs 2 --out-dir " + two);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("fold 2/2 started"), std::string::npos) << r.out;
  // the same folds, weights and accuracies whichever way they were run
  for (const char* f : {"fold0.pt", "fold1.pt", "model.pt", "confusion.txt"})
    EXPECT_TRUE(fileBytes(one + "/" + f) == fileBytes(two + "/" + f)) << f;
  // a bad preset is refused before any fold starts
  r = run(train + " --jobs 2 --out-dir " + two + " --set Network.preset=huge");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("huge"), std::string::npos) << r.out;
}

TEST(HapticSimulate, EveryCourseOfMapsIsWalkedAlongItsOwnLoop)
{
  for (const char* c : {"channel", "sparse", "stairs", "mosaic", "gallery"})
  {
    const auto out = tmpDir(std::string("course_") + c);
    const auto r =
        run(kBin + "/haptic-simulate --config " + kSrc + "/config_ini/exp3_sim.ini --course " +
            kSrc + "/maps/" + c + "/course.txt --distance 4 --seed 2 --out-dir " + out);
    ASSERT_EQ(r.code, 0) << c << ": " << r.out;
    EXPECT_TRUE(mrpt::system::fileExists(out + "/map_class.ini")) << c;
    EXPECT_NE(r.out.find("maps/" + std::string(c) + "/course.txt"), std::string::npos) << r.out;
  }
  const auto bad = tmpDir("course_nowalk");
  writeBytes(bad + "/c.txt", "bounds 0 1 0 1\n");
  const auto r = run(kBin + "/haptic-simulate --config " + kSrc +
                     "/config_ini/exp3_sim.ini --course " + bad + "/c.txt --out-dir " + bad + "/o");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("no 'walk' line"), std::string::npos) << r.out;
}

namespace
{
/** --set arguments that swap the shipped ini's class map for the survey haptic-simulate
 *  wrote in `sim` (its files and origin; the shipped likelihood options stay). */
std::string surveyedMapArgs(const std::string& sim)
{
  const std::string ini = fileBytes(sim + "/map_class.ini");
  const std::string mo = " --set MAPS_terrainClassGridMap_00_creationOpts.";
  std::string args =
      mo + "file=" + sim + "/map_class.png" + mo + "class_file=" + sim + "/map_class_classes.png";
  for (const char* k : {"x_min", "y_min"})
  {
    std::smatch m;
    if (!std::regex_search(ini, m, std::regex(std::string(k) + " += ([-0-9.]+)")))
      throw std::runtime_error(sim + "/map_class.ini has no " + k);
    args += mo + k + "=" + m[1].str();
  }
  return args;
}
}  // namespace

TEST(HapticLocalize, ABurstForcedOnTheRepeatingChannelLeavesTheEstimateAsWithoutRecovery)
{
  // 25 m of maps/channel; at step 200 (x ~ 14 m) the robot walks among grates 2.5 m apart,
  // between the gravel and the sand: the burst's rival holds places that fit the feet as
  // well as the truth, and must not move the estimate
  const auto sim = tmpDir("chsim");
  const auto s =
      run(kBin + "/haptic-simulate --config " + kSrc + "/config_ini/exp3_sim.ini --course " + kSrc +
          "/maps/channel/course.txt --distance 25 --seed 4 --out-dir " + sim);
  ASSERT_EQ(s.code, 0) << s.out;
  const std::string base = kBin + "/haptic-localize -q --config " + kSrc +
                           "/config_ini/exp3_hlgc.ini --rawlog " + sim + "/run.rawlog" +
                           surveyedMapArgs(sim);
  const auto off = tmpDir("choff"), on = tmpDir("chon");
  const auto a = run(base + " --set Recovery.enabled=false --out-dir " + off);
  ASSERT_EQ(a.code, 0) << a.out;
  const auto b = run(base + " --burst-at 200 --out-dir " + on);
  ASSERT_EQ(b.code, 0) << b.out;
  // the rival was drawn at step 200 and dropped later
  std::istringstream stats(fileBytes(on + "/stats.csv"));
  std::string line, header;
  std::getline(stats, header);
  ASSERT_NE(header.find(",injected,"), std::string::npos);
  const auto fields = [](const std::string& l)
  {
    std::vector<std::string> f;
    std::istringstream ls(l);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    return f;
  };
  const auto h = fields(header);
  int drawnAt = -1, verdict = 0;
  while (std::getline(stats, line))
  {
    const auto f = fields(line);
    ASSERT_EQ(f.size(), h.size());
    const auto col = [&](const char* n)
    { return f[std::size_t(std::find(h.begin(), h.end(), n) - h.begin())]; };
    if (std::stoi(col("injected")) > 0) drawnAt = std::stoi(col("step"));
    if (col("verdict") != "0") verdict = std::stoi(col("verdict"));
  }
  EXPECT_EQ(drawnAt, 200);
  EXPECT_EQ(verdict, -1) << "the rival was dropped";
  const auto e = fileBytes(on + "/estimate.tum");
  EXPECT_FALSE(e.empty());
  EXPECT_TRUE(e == fileBytes(off + "/estimate.tum")) << "the forced burst moved the estimate";
  // without recovery the option is an error, not a silent no-op
  const auto c = run(base + " --set Recovery.enabled=false --burst-at 200 --out-dir " + off);
  EXPECT_NE(c.code, 0);
  EXPECT_NE(c.out.find("--burst-at"), std::string::npos) << c.out;
}

namespace
{
/** x, y of each pose of a TUM file. */
std::vector<std::pair<double, double>> tumXY(const std::string& file)
{
  std::vector<std::pair<double, double>> xy;
  std::istringstream in(fileBytes(file));
  for (std::string l; std::getline(in, l);)
  {
    if (l.empty() || l[0] == '#') continue;
    std::istringstream ls(l);
    double t, x, y;
    ls >> t >> x >> y;
    xy.emplace_back(x, y);
  }
  return xy;
}
}  // namespace

TEST(HapticLocalize, ARestartAtTheTruthFollowsTheCarriedRobot)
{
  // the reference run of a kidnapping: restarted at the true pose after the carry's step,
  // the filter tracks the carried robot; the same run without it stays lost for a while
  const auto d = tmpDir("restart");
  const auto s =
      run(kBin + "/haptic-simulate --config " + kSrc + "/config_ini/exp3_sim.ini --course " + kSrc +
          "/maps/mosaic/course.txt --distance 12 --seed 3 --kidnap-at 100 "
          "--kidnap 1.0,0.5,30 --out-dir " +
          d + "/sim");
  ASSERT_EQ(s.code, 0) << s.out;
  const std::string base = kBin + "/haptic-localize -q --config " + kSrc +
                           "/config_ini/exp3_hlgc.ini --rawlog " + d + "/sim/run.rawlog" +
                           surveyedMapArgs(d + "/sim") + " --set Recovery.enabled=false";
  const auto a = run(base + " --out-dir " + d + "/plain");
  ASSERT_EQ(a.code, 0) << a.out;
  const auto b = run(base + " --restart-at 100 --out-dir " + d + "/ref");
  ASSERT_EQ(b.code, 0) << b.out;
  const auto gt = tumXY(d + "/ref/ground_truth.tum"), plain = tumXY(d + "/plain/estimate.tum"),
             ref = tumXY(d + "/ref/estimate.tum");
  ASSERT_EQ(gt.size(), ref.size());
  ASSERT_EQ(gt.size(), plain.size());
  ASSERT_GT(gt.size(), 180u);
  const auto err = [&](const std::vector<std::pair<double, double>>& e, std::size_t k)
  { return std::hypot(e[k].first - gt[k].first, e[k].second - gt[k].second); };
  EXPECT_LT(err(ref, 99), 0.2) << "tracked before the carry";
  EXPECT_GT(err(ref, 100), 0.5) << "step 100's estimate is the filter's before the restart";
  EXPECT_LT(err(ref, 101), 0.05) << "restarted at the truth";
  double eRef = 0, ePlain = 0;
  for (std::size_t k = 101; k < gt.size(); ++k) eRef += err(ref, k), ePlain += err(plain, k);
  eRef /= double(gt.size() - 101), ePlain /= double(gt.size() - 101);
  EXPECT_LT(eRef, 0.1);
  EXPECT_GT(ePlain, 0.4) << "without the restart the robot stays lost for a while";
  // best_trajectory.tum keeps one pose a step across the restart
  EXPECT_EQ(tumXY(d + "/ref/best_trajectory.tum").size(), gt.size());
  const auto c = run(base + " --restart-at 1,x --out-dir " + d + "/bad");
  EXPECT_NE(c.code, 0);
  EXPECT_NE(c.out.find("--restart-at"), std::string::npos) << c.out;
  // -1 (the last step, for --snapshots) is no step to restart at
  const auto e = run(base + " --restart-at -1 --out-dir " + d + "/bad");
  EXPECT_NE(e.code, 0);
  EXPECT_NE(e.out.find("'-1' is not a step number"), std::string::npos) << e.out;
}
