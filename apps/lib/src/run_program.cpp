// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/run_program.h>
#include <hmcl/common/ini.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>

#include <iostream>

namespace hmcl::apps
{
int run_program(const std::string& name, const std::function<int()>& body)
{
  try
  {
    return body();
  }
  catch (const TCLAP::ArgException& e)
  {
    std::cerr << name << ": error: " << e.error() << " (" << e.argId() << ")\n";
    return 2;
  }
  catch (const std::exception& e)
  {
    std::cerr << name << ": error: " << hmcl::common::errorMessage(e) << "\n";
    return 1;
  }
}
}  // namespace hmcl::apps
