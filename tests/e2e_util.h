// SPDX-License-Identifier: BSD-3-Clause
// Helpers of the end-to-end tests: run a program, a scratch directory, read outputs.
#pragma once

#include <mrpt/system/filesystem.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace hmcl::e2e
{
const std::string kSrc = HMCL_SOURCE_DIR;
const std::string kBin = HMCL_BIN_DIR;
const std::string kLib = HMCL_LIB_DIR;
/** Prefix of a command running one of MRPT's programs with our plugins: in a sanitizer
 *  build (MRPT's programs are not) the sanitizers' runtimes, preloaded. */
#ifdef HMCL_SANITIZER_PRELOAD
const std::string kMrptTool = "LD_PRELOAD=" HMCL_SANITIZER_PRELOAD " ";
/** Streams replayed live run this many times slower than in a plain build: the localizer
 *  under the sanitizers is several times slower, and a live test must not drop datagrams. */
constexpr int kLiveSlowdown = 5;
#else
const std::string kMrptTool;
constexpr int kLiveSlowdown = 1;
#endif

struct RunResult
{
  int code;
  std::string out;
};

/** Runs a shell command; its exit code and what it printed (stdout and stderr). */
inline RunResult run(const std::string& cmd)
{
  RunResult r{0, {}};
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), int(buf.size()), p)) r.out += buf.data();
  const int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline std::string tmpDir(const std::string& name)
{
  const std::string d = mrpt::system::getTempFileName() + "_" + name;
  mrpt::system::createDirectory(d);
  return d;
}

inline std::string readFile(const std::string& f)
{
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/** The first number after "key": in a JSON text, or -1. */
inline double jsonNumber(const std::string& json, const std::string& key)
{
  std::smatch m;
  const std::regex re("\"" + key + "\": (-?[0-9.eE+-]+)");
  return std::regex_search(json, m, re) ? std::stod(m[1]) : -1;
}
/** "" if every row of a CSV file has as many fields as its header, else what is wrong. */
inline std::string csvShapeError(const std::string& file)
{
  std::istringstream in(readFile(file));
  std::string line;
  if (!std::getline(in, line)) return file + ": empty";
  auto fields = [](const std::string& l)
  { return std::size_t(std::count(l.begin(), l.end(), ',')) + 1; };
  const std::size_t n = fields(line);
  for (std::size_t row = 2; std::getline(in, line); ++row)
    if (!line.empty() && fields(line) != n)
      return file + ":" + std::to_string(row) + ": " + std::to_string(fields(line)) +
             " fields, the header has " + std::to_string(n);
  return {};
}
}  // namespace hmcl::e2e
