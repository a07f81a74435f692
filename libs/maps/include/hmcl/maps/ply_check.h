// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <string>

namespace hmcl::maps
{
/** Checks that `file` is a well-formed PLY point cloud before MRPT's importer reads it (the
 *  importer crashes on some malformed files instead of reporting them): the header (magic,
 *  format ascii / binary_little_endian / binary_big_endian 1.0, elements and properties of
 *  known types, end_header), a `vertex` element with x, y and z, and a body holding every
 *  element row the header declares (ascii: one line of numbers per row; binary: the exact
 *  byte count, list properties walked). Throws std::runtime_error naming the file and what
 *  is wrong; returns the number of vertices. */
std::size_t checkPLY(const std::string& file);
}  // namespace hmcl::maps
