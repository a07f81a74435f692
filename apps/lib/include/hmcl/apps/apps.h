// SPDX-License-Identifier: BSD-3-Clause
#pragma once

namespace hmcl::apps
{
/** The programs' logic; each returns the process exit code and prints errors itself
 *  ("<program>: error: ..."). The `main`s only forward to these. */
int localize_main(int argc, char** argv);
int simulate_main(int argc, char** argv);
int eval_main(int argc, char** argv);
int terrain_train_main(int argc, char** argv);
int terrain_classify_main(int argc, char** argv);
}  // namespace hmcl::apps
