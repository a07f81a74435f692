// SPDX-License-Identifier: BSD-3-Clause
#pragma once

namespace hmcl::obs
{
/** Registers every hmcl::obs class with MRPT's RTTI. It also runs automatically
 *  when the shared library is loaded (MRPT_INITIALIZER); calling it is harmless and
 *  forces the linker to keep the library. */
void registerAllClasses();
}  // namespace hmcl::obs
