// SPDX-License-Identifier: BSD-3-Clause
// Helpers of the end-to-end tests: run a program, a scratch directory, read outputs.
#pragma once

#include <mrpt/system/filesystem.h>
#include <sys/wait.h>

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
}  // namespace hmcl::e2e
