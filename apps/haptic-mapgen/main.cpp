// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/apps.h>

int main(int argc, char** argv)
{
  return hmcl::apps::mapgen_main(argc, argv);
}
