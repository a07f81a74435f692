// SPDX-License-Identifier: BSD-3-Clause
// Runs a fuzz target's entry point over files without libFuzzer (the normal build's
// regression tests):  fuzz_<target>_replay [--seeds] FILE|DIR...
//   --seeds: also the target's generated seeds (hmcl::fuzz::seeds()).
// A directory is read recursively (README* skipped); a missing one holds no inputs yet.
// A finding aborts (or a sanitizer reports it), so the test fails.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_common.h"

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size);

namespace fs = std::filesystem;

namespace
{
void run(const std::string& label, const std::string& bytes)
{
  std::printf("  %s (%zu bytes)\n", label.c_str(), bytes.size());
  std::fflush(stdout);
  // a copy of exactly the input's size, so reads past the end are caught by ASan
  std::vector<uint8_t> buf(bytes.begin(), bytes.end());
  LLVMFuzzerTestOneInput(buf.empty() ? nullptr : buf.data(), buf.size());
}
}  // namespace

int main(int argc, char** argv)
{
  LLVMFuzzerInitialize(&argc, &argv);
  std::size_t n = 0;
  for (int i = 1; i < argc; ++i)
  {
    if (std::strcmp(argv[i], "--seeds") == 0)
    {
      for (const auto& [name, bytes] : hmcl::fuzz::seeds()) run("seed " + name, bytes), ++n;
      continue;
    }
    std::vector<fs::path> files;
    if (fs::is_directory(argv[i]))
    {
      for (const auto& e : fs::recursive_directory_iterator(argv[i]))
        if (e.is_regular_file() && e.path().filename().string().rfind("README", 0) != 0)
          files.push_back(e.path());
      std::sort(files.begin(), files.end());
    }
    else if (fs::exists(argv[i]))
      files.push_back(argv[i]);
    else if (fs::path(argv[i]).extension().empty())
      continue;  // a regression folder not made yet
    else
    {
      std::fprintf(stderr, "no such input: %s\n", argv[i]);
      return 2;
    }
    for (const auto& f : files)
    {
      std::ifstream in(f, std::ios::binary);
      std::stringstream ss;
      ss << in.rdbuf();
      run(f.string(), ss.str());
      ++n;
    }
  }
  std::printf("%zu inputs, no finding\n", n);
  return 0;
}
