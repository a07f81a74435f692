// SPDX-License-Identifier: BSD-3-Clause
#include "fuzz_common.h"

#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace hmcl::fuzz
{
namespace
{
const std::string kFileMark = "\n%%file ";

void removeScratch()
{
  std::error_code ec;
  fs::remove_all(scratchDir(), ec);
}

bool allowedName(const std::string& n)
{
  if (n.empty() || n.size() > 64 || n.front() == '/' || n.back() == '/' ||
      n.find("..") != std::string::npos || n.find("//") != std::string::npos || n == "." ||
      n.rfind("./", 0) == 0 || n.find("/./") != std::string::npos ||
      (n.size() >= 2 && n.compare(n.size() - 2, 2, "/.") == 0))
    return false;
  for (char c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
          c == '/'))
      return false;
  return true;
}
}  // namespace

std::string sourceFile(const std::string& relPath)
{
  const std::string p = std::string(HMCL_SOURCE_DIR) + "/" + relPath;
  std::ifstream f(p, std::ios::binary);
  if (!f) throw std::runtime_error("fuzz seeds: cannot read '" + p + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

const std::string& scratchDir()
{
  // never destroyed: removeScratch runs at exit, after the static objects made later
  static const std::string* dir = []
  {
    const char* t = std::getenv("TMPDIR");
    auto* d = new std::string(std::string(t && *t ? t : "/tmp") + "/hmcl-fuzz-" +
                              std::to_string(getpid()));
    fs::create_directories(*d);
    std::atexit(removeScratch);
    return d;
  }();
  return *dir;
}

void clearScratch()
{
  for (const auto& e : fs::directory_iterator(scratchDir())) fs::remove_all(e.path());
}

std::string writeScratch(const std::string& name, const std::string& bytes)
{
  const fs::path p = fs::path(scratchDir()) / name;
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
  if (!f) fail("cannot write scratch file " + p.string());
  return p.string();
}

bool splitBundle(const uint8_t* data, std::size_t size, Bundle& out,
                 const std::vector<std::string>& own)
{
  const std::string s(reinterpret_cast<const char*>(data), size);
  out = {};
  std::size_t pos = s.find(kFileMark);
  out.first = s.substr(0, pos);
  std::set<std::string> names;
  while (pos != std::string::npos)
  {
    const std::size_t nameAt = pos + kFileMark.size();
    const std::size_t eol = s.find('\n', nameAt);
    if (eol == std::string::npos) return false;
    std::string name = s.substr(nameAt, eol - nameAt);
    if (!allowedName(name) || !names.insert(name).second) return false;
    pos = s.find(kFileMark, eol);
    out.files.emplace_back(
        std::move(name),
        s.substr(eol + 1, pos == std::string::npos ? std::string::npos : pos - eol - 1));
  }
  // a file and a folder of the same name cannot both be written, among the bundle's files
  // and the harness's own (a bundle file of an own name is left to the harness)
  names.insert(own.begin(), own.end());
  for (const auto& n : names)
    for (std::size_t k = n.find('/'); k != std::string::npos; k = n.find('/', k + 1))
      if (names.count(n.substr(0, k))) return false;
  return true;
}

std::string joinBundle(const Bundle& b)
{
  std::string s = b.first;
  for (const auto& [name, bytes] : b.files) s += kFileMark + name + "\n" + bytes;
  return s;
}

void expectNamed(const std::exception& e, const std::string& name)
{
  expectNamedAny(e, {name});
}

void expectNamedAny(const std::exception& e, const std::vector<std::string>& names)
{
  const std::string what = e.what();
  note("error: " + what);
  if (what.empty()) fail("an error with an empty message");
  for (const auto& n : names)
    if (what.find(n) != std::string::npos) return;
  fail("an error that does not name '" + names.front() + "': " + what);
}

void note(const std::string& what)
{
  static const bool verbose = std::getenv("HMCL_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "    %s\n", what.c_str());
}

void fail(const std::string& why)
{
  std::fprintf(stderr, "hmcl-fuzz finding: %s\n", why.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace hmcl::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size)
{
  hmcl::fuzz::testOneInput(data, size);
  return 0;
}

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
  const char* dir = std::getenv("HMCL_FUZZ_WRITE_SEEDS");
  if (!dir || !*dir)
  {
    // no valid input of a target's max_len makes MRPT need a block this large; corrupt counts
    // ask for up to gigabytes, which MRPT would fill first
    const char* mb = std::getenv("HMCL_FUZZ_ALLOC_LIMIT_MB");  // to look into a finding
    hmcl::fuzz::refuseLargeMrptAllocations(mb ? std::size_t(std::atol(mb)) << 20
                                              : std::size_t(4) << 20);
    return 0;
  }
  fs::create_directories(dir);
  std::size_t n = 0;
  for (const auto& [name, bytes] : hmcl::fuzz::seeds())
  {
    std::ofstream f(fs::path(dir) / name, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
    if (!f) hmcl::fuzz::fail("cannot write seed " + name);
    ++n;
  }
  std::printf("wrote %zu seeds to %s\n", n, dir);
  std::exit(0);
}
