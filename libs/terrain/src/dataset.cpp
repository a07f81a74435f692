// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/terrain/dataset.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace hmcl::terrain
{
namespace
{
std::vector<std::string> splitCsv(const std::string& line)
{
  std::vector<std::string> out;
  std::string cur;
  for (char c : line)
  {
    if (c == ',')
    {
      out.push_back(cur);
      cur.clear();
    }
    else if (c != '\r')
      cur.push_back(c);
  }
  out.push_back(cur);
  for (auto& s : out)
  {
    const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    s = b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  }
  return out;
}

[[noreturn]] void fail(const std::string& file, std::size_t line, const std::string& why)
{
  throw std::runtime_error(file + ":" + std::to_string(line) + ": " + why);
}

double toNumber(const std::string& s, const std::string& file, std::size_t line)
{
  std::size_t used = 0;
  double v = 0;
  try
  {
    v = std::stod(s, &used);
  }
  catch (const std::exception&)
  {
    fail(file, line, "'" + s + "' is not a number");
  }
  if (used != s.size()) fail(file, line, "'" + s + "' is not a number");
  if (!std::isfinite(v)) fail(file, line, "non-finite value");
  return v;
}

void readSignal(Sample& smp, std::vector<std::string>& channels, const std::string& path)
{
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open sample file");
  std::string line;
  if (!std::getline(f, line)) fail(path, 1, "empty file (expected a header of channel names)");
  const auto header = splitCsv(line);
  for (const auto& h : header)
    if (h.empty() || std::isdigit(static_cast<unsigned char>(h[0])) || h[0] == '-')
      fail(path, 1, "expected a header of channel names, got '" + line + "'");
  if (channels.empty())
    channels = header;
  else if (header != channels)
    fail(path, 1, "channels differ from the first sample's");
  std::size_t n = 1;
  while (std::getline(f, line))
  {
    ++n;
    if (line.empty()) continue;
    const auto cells = splitCsv(line);
    if (cells.size() != channels.size())
      fail(path, n,
           "expected " + std::to_string(channels.size()) + " values, got " +
               std::to_string(cells.size()));
    for (const auto& c : cells) smp.data.push_back(float(toNumber(c, path, n)));
  }
  smp.length = smp.data.size() / channels.size();
  if (smp.length == 0) fail(path, n, "no samples");
}
}  // namespace

Dataset load_dataset(const std::string& dir)
{
  const std::string indexFile = dir + "/index.csv";
  std::ifstream idx(indexFile);
  if (!idx) throw std::runtime_error(indexFile + ": cannot open dataset index");
  std::string line;
  if (!std::getline(idx, line)) fail(indexFile, 1, "empty index");
  const auto header = splitCsv(line);
  const bool hasGroup = header.size() == 4;
  if (!(header.size() == 3 || hasGroup) || header[0] != "file" || header[1] != "label" ||
      header[2] != "rate_hz" || (hasGroup && header[3] != "group"))
    fail(indexFile, 1, "expected the header 'file,label,rate_hz[,group]'");
  Dataset ds;
  std::vector<std::string> labels;
  std::size_t n = 1;
  while (std::getline(idx, line))
  {
    ++n;
    if (line.empty()) continue;
    const auto cells = splitCsv(line);
    if (cells.size() != header.size())
      fail(indexFile, n, "expected " + std::to_string(header.size()) + " columns");
    if (cells[0].empty() || cells[1].empty()) fail(indexFile, n, "empty file or label");
    Sample s;
    s.file = cells[0];
    s.rate_hz = toNumber(cells[2], indexFile, n);
    if (s.rate_hz <= 0) fail(indexFile, n, "rate_hz must be > 0");
    s.group = hasGroup ? cells[3] : std::string();
    labels.push_back(cells[1]);
    readSignal(s, ds.channels, dir + "/" + s.file);
    ds.samples.push_back(std::move(s));
  }
  if (ds.samples.empty()) fail(indexFile, n, "the index lists no samples");
  ds.classes = labels;
  std::sort(ds.classes.begin(), ds.classes.end());
  ds.classes.erase(std::unique(ds.classes.begin(), ds.classes.end()), ds.classes.end());
  for (std::size_t i = 0; i < ds.samples.size(); ++i)
    ds.samples[i].label =
        int(std::lower_bound(ds.classes.begin(), ds.classes.end(), labels[i]) - ds.classes.begin());
  return ds;
}

}  // namespace hmcl::terrain
