// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/maps/ply_check.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace hmcl::maps
{
namespace
{
/** Size in bytes of a PLY scalar type, 0 if unknown. */
std::size_t typeSize(const std::string& t)
{
  static const std::map<std::string, std::size_t> k = {
      {"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},  {"short", 2}, {"ushort", 2},
      {"int16", 2}, {"uint16", 2},  {"int", 4},    {"uint", 4},   {"int32", 4}, {"uint32", 4},
      {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = k.find(t);
  return it == k.end() ? 0 : it->second;
}

struct Property
{
  std::string name;
  std::size_t size = 0;       ///< scalar size, or the list items' size
  std::size_t countSize = 0;  ///< > 0: a list, with a count of this size
};
struct Element
{
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
};

/** MRPT's reader takes lines of at most 4094 characters (longer ones it splits). */
constexpr std::size_t kMaxLine = 4000;

/** The words of a line (without its '\r') as MRPT's reader has them: separated by spaces
 *  and tabs; a NUL ends the line. */
void splitWords(const std::string& line, std::vector<std::string>& words)
{
  words.clear();
  std::string cur;
  for (std::size_t i = 0; i < line.size() && line[i] != '\0'; ++i)
  {
    const char c = line[i];
    if (c == '\r' && i + 1 == line.size()) break;
    if (c == ' ' || c == '\t')
    {
      if (!cur.empty()) words.push_back(cur), cur.clear();
    }
    else
      cur.push_back(c);
  }
  if (!cur.empty()) words.push_back(cur);
}

/** A whole word that is a decimal number (strtod's syntax, no hex, inf or nan). */
bool isNumber(const std::string& w)
{
  if (w.empty() || w.find_first_not_of("0123456789+-.eE") != std::string::npos) return false;
  char* end = nullptr;
  std::strtod(w.c_str(), &end);
  return end == w.c_str() + w.size();
}

/** A list's count: a whole non-negative integer word below 2^31. */
std::optional<uint64_t> listCount(const std::string& w)
{
  if (w.empty() || w.size() > 10 || w.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  const uint64_t v = std::stoull(w);
  if (v >= (uint64_t(1) << 31)) return std::nullopt;
  return v;
}

uint64_t readCount(const char* p, std::size_t n, bool bigEndian)
{
  uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i)
    v |= uint64_t(uint8_t(p[bigEndian ? n - 1 - i : i])) << (8 * i);
  return v;  // counts are unsigned in practice; a negative signed one reads huge and fails
}
}  // namespace

std::size_t checkPLY(const std::string& file)
{
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("point cloud file not found: '" + file + "'");
  const auto fail = [&](const std::string& why)
  { throw std::runtime_error("malformed PLY file '" + file + "': " + why); };
  std::string line;
  if (!std::getline(in, line) || (line != "ply" && line != "ply\r")) fail("no 'ply' magic line");
  std::string format;
  std::vector<Element> elems;
  for (std::size_t n = 2;; ++n)
  {
    if (!std::getline(in, line)) fail("the header has no 'end_header'");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream s(line);
    std::string kw;
    s >> kw;
    const std::string at = "header line " + std::to_string(n) + ": ";
    if (line.size() > kMaxLine || line.find('\0') != std::string::npos)
      fail(at + "a line longer than " + std::to_string(kMaxLine) + " or holding a NUL");
    if (kw == "end_header") break;
    if (kw == "comment" || kw == "obj_info" || kw.empty()) continue;
    if (kw == "format")
    {
      std::string version;
      s >> format >> version;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        fail(at + "unknown format '" + format + "'");
      if (version != "1.0") fail(at + "unknown version '" + version + "'");
    }
    else if (kw == "element")
    {
      Element e;
      if (!(s >> e.name >> e.count)) fail(at + "'element' needs a name and a count");
      if (e.count > (uint64_t(1) << 34)) fail(at + "implausible element count");
      elems.push_back(e);
    }
    else if (kw == "property")
    {
      if (elems.empty()) fail(at + "'property' before any 'element'");
      Property p;
      std::string t;
      s >> t;
      if (t == "list")
      {
        std::string ct, it;
        s >> ct >> it >> p.name;
        p.countSize = typeSize(ct), p.size = typeSize(it);
        if (!p.countSize || !p.size || p.name.empty()) fail(at + "malformed 'property list'");
        if (ct.find("float") != std::string::npos || ct == "double")
          fail(at + "the count of a 'property list' must be of an integer type, not '" + ct + "'");
      }
      else
      {
        s >> p.name;
        p.size = typeSize(t);
        if (!p.size || p.name.empty()) fail(at + "unknown property type '" + t + "'");
      }
      elems.back().props.push_back(p);
    }
    else
      fail(at + "unknown keyword '" + kw + "'");
  }
  if (format.empty()) fail("the header has no 'format' line");
  const Element* vertex = nullptr;
  for (const auto& e : elems)
    if (e.name == "vertex") vertex = &e;
  if (!vertex) fail("no 'vertex' element");
  for (const char* axis : {"x", "y", "z"})
  {
    bool found = false;
    for (const auto& p : vertex->props) found = found || (p.name == axis && !p.countSize);
    if (!found) fail(std::string("the vertex element has no scalar property '") + axis + "'");
  }

  if (format == "ascii")
  {
    // row by row as MRPT's reader splits them: words between spaces and tabs, one per scalar
    // and per list count and item (it reads missing words from beyond its word list)
    std::vector<std::string> words;
    for (const auto& e : elems)
      for (uint64_t r = 0; r < e.count; ++r)
      {
        const std::string row = "element '" + e.name + "' row " + std::to_string(r);
        do
          if (!std::getline(in, line))
            fail("truncated: " + row + " of " + std::to_string(e.count) + " is missing");
        while (line.find_first_not_of(" \t\r") == std::string::npos);
        if (line.size() > kMaxLine) fail(row + ": a line longer than " + std::to_string(kMaxLine));
        splitWords(line, words);
        std::size_t w = 0;
        for (const auto& p : e.props)
        {
          if (w >= words.size()) fail(row + ": property '" + p.name + "' is missing");
          if (!p.countSize)
          {
            if (!isNumber(words[w++])) fail(row + ": property '" + p.name + "' is not a number");
            continue;
          }
          const auto count = listCount(words[w++]);
          if (!count) fail(row + ": the count of list '" + p.name + "' is not a count");
          for (uint64_t k = 0; k < *count; ++k)
            if (w >= words.size() || !isNumber(words[w++]))
              fail(row + ": list '" + p.name + "' is short or not numbers");
        }
        if (w != words.size()) fail(row + ": more numbers than its properties");
      }
    return std::size_t(vertex->count);
  }
  // binary: walk the rows; fixed-size elements in one skip
  const bool big = format == "binary_big_endian";
  const auto body = in.tellg();
  in.seekg(0, std::ios::end);
  const uint64_t size = uint64_t(in.tellg() - body);
  in.seekg(body);
  uint64_t pos = 0;
  std::vector<char> buf(8);
  for (const auto& e : elems)
  {
    bool fixed = true;
    uint64_t row = 0;
    for (const auto& p : e.props) fixed = fixed && !p.countSize, row += p.size;
    if (fixed)
    {
      pos += row * e.count;
      if (pos > size) break;
      continue;
    }
    for (uint64_t r = 0; r < e.count && pos <= size; ++r)
      for (const auto& p : e.props)
      {
        if (!p.countSize)
        {
          pos += p.size;
          continue;
        }
        if (pos + p.countSize > size)
        {
          pos = size + 1;
          break;
        }
        in.seekg(body + std::streamoff(pos));
        in.read(buf.data(), std::streamsize(p.countSize));
        pos += p.countSize + readCount(buf.data(), p.countSize, big) * p.size;
      }
  }
  if (pos > size)
    fail("truncated: the header declares more data than the file's " + std::to_string(size) +
         " bytes after it");
  if (pos < size) fail(std::to_string(size - pos) + " bytes after the declared data");
  return std::size_t(vertex->count);
}
}  // namespace hmcl::maps
