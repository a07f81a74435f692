// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <utility>
#include <vector>

/** Shared by the libFuzzer targets of fuzz/ (doc/fuzzing.md). Each target defines
 *  hmcl::fuzz::testOneInput (run by this file's LLVMFuzzerTestOneInput) and
 *  hmcl::fuzz::seeds(); LLVMFuzzerInitialize writes the seeds to $HMCL_FUZZ_WRITE_SEEDS and
 *  exits when that variable is set (scripts/fuzz.sh builds its seed corpus that way). The same
 * sources build with GCC into a replay program (replay_main.cpp) that runs the seeds and
 * fuzz/regressions/<target>/ in ctest. */
namespace hmcl::fuzz
{
/** One input through the target's parser and its checks (a finding aborts). */
int testOneInput(const uint8_t* data, std::size_t size);

/** A seed input: a file name (unique within the target) and its bytes. */
using Seed = std::pair<std::string, std::string>;

/** The target's seed inputs, made from the repository's own small files (defined by each
 *  target). */
std::vector<Seed> seeds();

/** The bytes of a repository file (relative to the source tree); throws if unreadable. */
std::string sourceFile(const std::string& relPath);

/** A directory of this process (inputs that are files go there), removed at exit. */
const std::string& scratchDir();
/** Empties scratchDir() (a target calls it first for each input). */
void clearScratch();
/** Writes `bytes` to scratchDir()/name (name may hold '/': folders are made) and returns the
 *  path. */
std::string writeScratch(const std::string& name, const std::string& bytes);

/** A multi-file input: a first part, then files, each introduced by a line
 *  "\n%%file NAME\n" (NAME: letters, digits, '_', '-', '.', '/' without "..", at most 64
 *  characters). */
struct Bundle
{
  std::string first;
  std::vector<std::pair<std::string, std::string>> files;
};
/** Splits an input; false (the input is then skipped) if a file name is not allowed or the
 *  files cannot all be laid out in one folder: a file named as another's folder, among the
 *  bundle's files and `own`, the files the harness writes itself (e.g. "index.csv"). */
bool splitBundle(const uint8_t* data, std::size_t size, Bundle& out,
                 const std::vector<std::string>& own = {});
/** The inverse of splitBundle. */
std::string joinBundle(const Bundle& b);

/** Parsers of outside data report bad input with a message naming the file: aborts (a
 *  finding) when `e`'s message is empty or does not contain `name`. */
void expectNamed(const std::exception& e, const std::string& name);
/** expectNamed that accepts a message naming any of `names`. */
void expectNamedAny(const std::exception& e, const std::vector<std::string>& names);

/** Prints `what` to stderr when HMCL_FUZZ_VERBOSE is set (how an input was handled: to
 *  check seeds). */
void note(const std::string& what);

/** From now on, a block larger than `limit` bytes that MRPT's code asks for (its
 *  deserializers size containers from counts in the file, unchecked) is refused with
 *  std::bad_alloc, as when memory runs out, before it is allocated (alloc_limit.cpp).
 *  Blocks our own code asks for are never refused: a huge one stays a finding. */
void refuseLargeMrptAllocations(std::size_t limit);

/** Aborts with `why` (a finding of a property check). */
[[noreturn]] void fail(const std::string& why);

}  // namespace hmcl::fuzz
