// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/config/CConfigFileBase.h>
#include <mrpt/config/CConfigFileMemory.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <exception>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace hmcl::common
{
/** An ini file read into memory, remembering its path (for messages and relative paths),
 *  with optional `Section.key=value` overrides applied on top. Never writes the file. */
class IniFile : public mrpt::config::CConfigFileMemory
{
 public:
  /** Throws "config file 'F' not found" or names a malformed override. */
  explicit IniFile(const std::string& path, const std::vector<std::string>& overrides = {});
  const std::string& path() const { return m_path; }

 private:
  std::string m_path;
};

/** Name of the file behind a config source, or "<memory>" for in-memory sources. */
std::string configFileName(const mrpt::config::CConfigFileBase& cfg);

/** Directory used to resolve relative paths found in `cfg` (the ini's own directory;
 *  the current directory for in-memory sources). */
std::string configBaseDir(const mrpt::config::CConfigFileBase& cfg);

/** Resolves `path` against `baseDir` unless it is absolute or empty. */
std::string resolvePath(const std::string& baseDir, const std::string& path);

/** Throws std::runtime_error "file F, section [S]: unknown key 'k' (did you mean 'x'?)"
 *  if section `section` contains a key outside `allowed`. A missing section is fine. */
void checkKnownKeys(const mrpt::config::CConfigFileBase& cfg, const std::string& section,
                    const std::set<std::string>& allowed);

/** Throws "file F, section [S]: missing required key 'k'" if absent. */
void requireKey(const mrpt::config::CConfigFileBase& cfg, const std::string& section,
                const std::string& key);

/** Reads a double and checks lo <= v <= hi; throws naming file, section and key. */
double readDoubleInRange(const mrpt::config::CConfigFileBase& cfg, const std::string& section,
                         const std::string& key, double defaultValue, double lo, double hi);

/** `s` as a decimal integer in [lo, hi] when the whole of it is one (an optional '-', then
 *  digits), else nullopt. */
std::optional<long long> parseInteger(const std::string& s, long long lo, long long hi);
/** `s` as a number (strtod's syntax: decimal, hex float, inf, nan) when the whole of it is
 *  one, else nullopt. */
std::optional<double> parseNumber(const std::string& s);
/** `s` as `sep`-separated finite numbers (spaces around each allowed), else nullopt. */
inline std::optional<std::vector<double>> parseNumberList(const std::string& s, char sep = ',')
{
  std::vector<double> out;
  std::size_t a = 0;
  while (true)
  {
    const std::size_t b = std::min(s.find(sep, a), s.size());
    std::string item = s.substr(a, b - a);
    const auto f = item.find_first_not_of(" \t"), l = item.find_last_not_of(" \t");
    item = f == std::string::npos ? std::string() : item.substr(f, l - f + 1);
    const auto v = parseNumber(item);
    if (!v || !std::isfinite(*v)) return std::nullopt;
    out.push_back(*v);
    if (b == s.size()) return out;
    a = b + 1;
  }
}

/** An exception's message for a person: MRPT's exceptions (ours, once an MRPT call wraps
 *  them with MRPT_START / MRPT_END) carry call stacks and nest; this keeps any text before
 *  them and each one's message, outermost first, joined by " <- ". MRPT reads a message of
 *  the form "<where>]: <what>" as a location and a message ("file F, section [S]: key ..."
 *  comes out as "Location: file F, section [S" and "Message: : key ..."): they are put back
 *  together. Any other text is returned unchanged. */
std::string errorMessage(const std::exception& e);

/** The closest string in `candidates` to `s` (edit distance), or "" if none is close. */
std::string closestMatch(const std::string& s, const std::set<std::string>& candidates);

/** An enum value and its name in ini files; a table of these reads and writes the enum. */
template <class E>
struct TEnumName
{
  E value;
  const char* name;
};

/** The name of `v` in `table` (the first entry's if it is not there). */
template <class E, std::size_t N>
const char* enumName(E v, const TEnumName<E> (&table)[N])
{
  for (const auto& t : table)
    if (t.value == v) return t.name;
  return table[0].name;
}

/** The value named `s` in `table`; else throws "<where>: key 'k' must be a, b or c, not 's'". */
template <class E, std::size_t N>
E enumValue(const std::string& s, const TEnumName<E> (&table)[N], const std::string& key,
            const std::string& where)
{
  std::string names;
  for (std::size_t i = 0; i < N; ++i)
  {
    if (s == table[i].name) return table[i].value;
    names += (i == 0 ? "" : i + 1 == N ? " or " : ", ") + std::string(table[i].name);
  }
  throw std::runtime_error(where + ": key '" + key + "' must be " + names + ", not '" + s + "'");
}

}  // namespace hmcl::common
