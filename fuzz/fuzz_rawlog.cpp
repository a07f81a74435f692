// SPDX-License-Identifier: BSD-3-Clause
// Target: a rawlog file (plain or gzip) through haptic-localize's reader, read_rawlog, and
// the per-step checks, validate_step (apps/lib/src/rawlog_source.cpp).
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/obs/registration.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/serialization/CArchive.h>

#include <fstream>
#include <sstream>

#include "fuzz_common.h"

namespace
{
std::string plainBytes(const std::string& relPath)
{
  mrpt::io::CFileGZInputStream in(std::string(HMCL_SOURCE_DIR) + "/" + relPath);
  std::string s;
  char buf[65536];
  for (std::size_t n; (n = in.Read(buf, sizeof buf)) > 0;) s.append(buf, n);
  return s;
}

/** The first `n` steps of a committed rawlog, uncompressed. */
std::string firstSteps(const std::string& relPath, std::size_t n)
{
  const auto steps = hmcl::localize::read_rawlog(std::string(HMCL_SOURCE_DIR) + "/" + relPath);
  mrpt::io::CMemoryStream m;
  auto a = mrpt::serialization::archiveFrom(m);
  for (std::size_t k = 0; k < n && k < steps.size(); ++k)
  {
    if (steps[k].acts) a << *steps[k].acts;
    a << *steps[k].sf;
  }
  return std::string(static_cast<const char*>(m.getRawBufferData()), m.getTotalBytesCount());
}
}  // namespace

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  hmcl::obs::registerAllClasses();
  std::vector<Seed> s = {{"exp2_run.rawlog", plainBytes("rawlogs/exp2/run.rawlog")},
                         {"exp1_3steps.rawlog", firstSteps("rawlogs/exp1_short/run.rawlog", 3)},
                         {"exp3_2steps.rawlog", firstSteps("rawlogs/exp3_short/run.rawlog", 2)}};
  // one gzip-compressed file, as haptic-simulate writes them
  const std::string gz = scratchDir() + "/seed.rawlog.gz";
  {
    mrpt::io::CFileGZOutputStream out(gz);
    const auto& plain = s[1].second;
    out.Write(plain.data(), plain.size());
  }
  std::ifstream f(gz, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  s.emplace_back("exp1_3steps_gz.rawlog", ss.str());
  return s;
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  hmcl::obs::registerAllClasses();
  hmcl::fuzz::clearScratch();
  const std::string path =
      hmcl::fuzz::writeScratch("in.rawlog", std::string(reinterpret_cast<const char*>(data), size));
  try
  {
    std::ostringstream log;
    const auto steps = hmcl::localize::read_rawlog(path, &log);
    for (std::size_t k = 0; k < steps.size(); ++k)
    {
      hmcl::localize::validate_step(steps[k], path, k);
      hmcl::localize::find_pose(*steps[k].sf, "ground_truth");
    }
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, path);
  }
  return 0;
}
