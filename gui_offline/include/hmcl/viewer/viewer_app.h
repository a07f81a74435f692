// SPDX-License-Identifier: BSD-3-Clause
#pragma once

namespace hmcl::viewer
{
/** haptic-viewer: the exit code; errors go to stderr ("haptic-viewer: error: ...") and,
 *  when a window can open, into it. */
int viewer_main(int argc, char** argv);
}  // namespace hmcl::viewer
