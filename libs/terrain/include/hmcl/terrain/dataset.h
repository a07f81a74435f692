// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace hmcl::terrain
{
/** One touchdown: a variable-length L x C signal with its label. */
struct Sample
{
  std::vector<float> data;  ///< L x C, row-major (one row per time sample)
  std::size_t length = 0;   ///< L
  int label = -1;           ///< index into Dataset::classes
  double rate_hz = 0;
  std::string group;  ///< trial/session id (cross-validation keeps groups together)
  std::string file;
};

/** A terrain dataset (doc/dataset.md). Channel count and class names come from the data. */
struct Dataset
{
  std::vector<std::string> classes;   ///< sorted distinct labels
  std::vector<std::string> channels;  ///< column names of the signals (C = size)
  std::vector<Sample> samples;
  std::size_t numChannels() const { return channels.size(); }
};

/** Reads DIR/index.csv ("file,label,rate_hz[,group]") and every sample CSV it names (a
 *  header of channel names, then one row of C numbers per time sample). Throws
 *  std::runtime_error "file:line: reason" on any malformed or inconsistent file. */
Dataset load_dataset(const std::string& dir);

}  // namespace hmcl::terrain
