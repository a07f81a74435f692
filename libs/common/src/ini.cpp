// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/system/filesystem.h>
#include <mrpt/system/string_utils.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace hmcl::common
{
IniFile::IniFile(const std::string& path, const std::vector<std::string>& overrides) : m_path(path)
{
  if (!mrpt::system::fileExists(path))
    throw std::runtime_error("config file '" + path + "' not found");
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  try
  {
    setContent(ss.str());  // MRPT's parser and its preprocessor (@define, ${var}, $eval{})
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error("config file '" + path + "': " + errorMessage(e));
  }
  for (const auto& o : overrides)
  {
    const auto dot = o.find('.'), eq = o.find('=');
    if (dot == std::string::npos || eq == std::string::npos || dot == 0 || eq < dot + 2)
      throw std::runtime_error("bad override '" + o + "': expected Section.key=value");
    write(o.substr(0, dot), o.substr(dot + 1, eq - dot - 1), o.substr(eq + 1));
  }
}

std::string configFileName(const mrpt::config::CConfigFileBase& cfg)
{
  if (const auto* m = dynamic_cast<const IniFile*>(&cfg)) return m->path();
  if (const auto* f = dynamic_cast<const mrpt::config::CConfigFile*>(&cfg))
    return f->getAssociatedFile();
  return "<memory>";
}

std::string configBaseDir(const mrpt::config::CConfigFileBase& cfg)
{
  if (const auto* m = dynamic_cast<const IniFile*>(&cfg))
  {
    const std::string dir = mrpt::system::extractFileDirectory(m->path());
    return dir.empty() ? std::string("./") : dir;
  }
  if (const auto* f = dynamic_cast<const mrpt::config::CConfigFile*>(&cfg))
  {
    const std::string dir = mrpt::system::extractFileDirectory(f->getAssociatedFile());
    return dir.empty() ? std::string("./") : dir;
  }
  return "./";
}

std::string resolvePath(const std::string& baseDir, const std::string& path)
{
  if (path.empty() || path.front() == '/' || baseDir.empty()) return path;
  std::string b = baseDir;
  if (b.back() != '/') b.push_back('/');
  return b + path;
}

namespace
{
std::size_t editDistance(const std::string& a, const std::string& b)
{
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
  {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
    {
      const std::size_t sub =
          prev[j - 1] + (std::tolower(a[i - 1]) == std::tolower(b[j - 1]) ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string where(const mrpt::config::CConfigFileBase& cfg, const std::string& section)
{
  return "file " + configFileName(cfg) + ", section [" + section + "]";
}
}  // namespace

std::string errorMessage(const std::exception& e)
{
  static const std::string kHead = "==== MRPT exception ====";
  const std::string w = e.what();
  const std::size_t first = w.find(kHead);
  if (first == std::string::npos) return w;
  std::string out = w.substr(0, first);
  std::vector<std::string> parts;
  using mrpt::system::trim;
  std::string msg, loc;
  bool inStack = false, inBlock = false;
  const auto flush = [&]()
  {
    if (!inBlock) return;
    // "<where>]: <what>" split by MRPT at the bracket: whole again
    std::string m = !loc.empty() && msg.rfind(": ", 0) == 0 ? loc + "]" + msg : msg;
    if (!m.empty()) parts.push_back(m);
    msg.clear(), loc.clear();
    inBlock = false;
  };
  std::istringstream in(w.substr(first));
  std::string line;
  while (std::getline(in, line))
  {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find(kHead) != std::string::npos)
    {
      flush();
      inBlock = true, inStack = false;
    }
    else if (line.rfind("Call stack backtrace:", 0) == 0)
      inStack = true;
    else if (inStack && line.rfind("[", 0) == 0)
      continue;  // a frame
    else if (line.rfind("Message:", 0) == 0)
      msg = trim(line.substr(8));
    else if (line.rfind("Location:", 0) == 0)
      loc = trim(line.substr(9));
    else if (trim(line) == "Original exception:")
      continue;  // the nested exception's block follows
    else if (line.find_first_not_of(" \t]") != std::string::npos)
      msg += (msg.empty() ? "" : " ") + trim(line);
  }
  flush();
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? " <- " : "") + parts[i];
  return out;
}

std::string closestMatch(const std::string& s, const std::set<std::string>& candidates)
{
  std::string best;
  std::size_t bestD = std::max<std::size_t>(2, s.size() / 3) + 1;
  for (const auto& c : candidates)
  {
    const auto d = editDistance(s, c);
    if (d < bestD)
    {
      bestD = d;
      best = c;
    }
  }
  return best;
}

void checkKnownKeys(const mrpt::config::CConfigFileBase& cfg, const std::string& section,
                    const std::set<std::string>& allowed)
{
  if (!cfg.sectionExists(section)) return;
  std::vector<std::string> keys;
  cfg.getAllKeys(section, keys);
  for (const auto& k : keys)
  {
    if (allowed.count(k)) continue;
    std::string msg = where(cfg, section) + ": unknown key '" + k + "'";
    const auto hint = closestMatch(k, allowed);
    if (!hint.empty()) msg += " (did you mean '" + hint + "'?)";
    throw std::runtime_error(msg);
  }
}

void requireKey(const mrpt::config::CConfigFileBase& cfg, const std::string& section,
                const std::string& key)
{
  if (!cfg.keyExists(section, key))
    throw std::runtime_error(where(cfg, section) + ": missing required key '" + key + "'");
}

std::optional<long long> parseInteger(const std::string& s, long long lo, long long hi)
{
  if (s.empty() || !(std::isdigit(static_cast<unsigned char>(s[0])) || s[0] == '-'))
    return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno == ERANGE || end != s.c_str() + s.size() || v < lo || v > hi) return std::nullopt;
  return v;
}

std::optional<double> parseNumber(const std::string& s)
{
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

double readDoubleInRange(const mrpt::config::CConfigFileBase& cfg, const std::string& section,
                         const std::string& key, double defaultValue, double lo, double hi)
{
  double v = defaultValue;
  if (cfg.keyExists(section, key))
  {
    const std::string s = cfg.read_string(section, key, "");
    try
    {
      std::size_t used = 0;
      v = std::stod(s, &used);
      if (s.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(s);
    }
    catch (const std::exception&)
    {
      throw std::runtime_error(where(cfg, section) + ": key '" + key + "' is not a number: '" + s +
                               "'");
    }
  }
  if (!(v >= lo && v <= hi))
    throw std::runtime_error(where(cfg, section) + ": key '" + key + "' = " + std::to_string(v) +
                             " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) +
                             "]");
  return v;
}

}  // namespace hmcl::common
