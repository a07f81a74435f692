// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/apps.h>

int main(int argc, char** argv)
{
  return hmcl::apps::terrain_classify_main(argc, argv);
}
