// SPDX-License-Identifier: BSD-3-Clause
#pragma once

namespace hmcl::maps
{
/** Registers every hmcl::maps class with MRPT's RTTI (also done automatically when the
 *  shared library loads). Calling it keeps the library linked. */
void registerAllClasses();
}  // namespace hmcl::maps
