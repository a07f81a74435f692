// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/viewer/viewer_app.h>

int main(int argc, char** argv)
{
  return hmcl::viewer::viewer_main(argc, argv);
}
