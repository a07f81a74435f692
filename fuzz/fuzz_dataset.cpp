// SPDX-License-Identifier: BSD-3-Clause
// Target: a terrain dataset directory (doc/dataset.md) through load_dataset (libs/terrain
// dataset.cpp): a bundle (fuzz_common.h) of index.csv, then the sample files it names.
#include <hmcl/terrain/dataset.h>

#include <sstream>

#include "fuzz_common.h"

namespace
{
std::string sample(int seed, int rows)
{
  std::ostringstream s;
  s << "fx,fy,fz,tx,ty,tz\n";
  for (int r = 0; r < rows; ++r)
  {
    for (int c = 0; c < 6; ++c)
      s << (c ? "," : "") << (c == 2 ? 75.0 + seed + r * 0.5 : 0.01 * (seed * 7 + r * 3 + c) - 0.2);
    s << "\n";
  }
  return s.str();
}

/** False if the index names a file outside the bundle (absolute, or with ".."). */
bool staysInBundle(const std::string& index)
{
  if (index.find("..") != std::string::npos) return false;
  std::istringstream in(index);
  for (std::string line; std::getline(in, line);)
  {
    const auto b = line.find_first_not_of(" \t");
    if (b != std::string::npos && line[b] == '/') return false;
  }
  return true;
}
}  // namespace

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  Bundle grouped;
  grouped.first =
      "file,label,rate_hz,group\nsamples/000000.csv,gum,400,session0\n"
      "samples/000001.csv,sand,400,session0\nsamples/000002.csv,gum,400,session1\n";
  for (int i = 0; i < 3; ++i)
    grouped.files.emplace_back("samples/00000" + std::to_string(i) + ".csv", sample(i, 4 + i));
  Bundle plain;
  plain.first = "file,label,rate_hz\r\na.csv, carpet ,200\r\n\r\nb.csv,foam,1e3\r\n";
  plain.files = {{"a.csv", sample(5, 3)}, {"b.csv", sample(6, 1)}};
  return {{"grouped", joinBundle(grouped)}, {"plain", joinBundle(plain)}};
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  hmcl::fuzz::Bundle b;
  if (!hmcl::fuzz::splitBundle(data, size, b, {"index.csv"}) || !staysInBundle(b.first)) return 0;
  hmcl::fuzz::clearScratch();
  hmcl::fuzz::writeScratch("index.csv", b.first);
  for (const auto& [name, bytes] : b.files)
    if (name != "index.csv") hmcl::fuzz::writeScratch(name, bytes);
  try
  {
    const auto ds = hmcl::terrain::load_dataset(hmcl::fuzz::scratchDir());
    hmcl::fuzz::note("read " + std::to_string(ds.samples.size()) + " samples");
    for (const auto& s : ds.samples)
      if (s.label < 0 || std::size_t(s.label) >= ds.classes.size() ||
          s.data.size() != s.length * ds.numChannels())
        hmcl::fuzz::fail("an inconsistent sample " + s.file);
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, hmcl::fuzz::scratchDir());
  }
  return 0;
}
