// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/config/CConfigFileBase.h>
#include <mrpt/config/CConfigFileMemory.h>

#include <memory>
#include <set>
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

/** The closest string in `candidates` to `s` (edit distance), or "" if none is close. */
std::string closestMatch(const std::string& s, const std::set<std::string>& candidates);

}  // namespace hmcl::common
