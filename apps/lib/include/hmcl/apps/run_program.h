// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <functional>
#include <string>

namespace hmcl::apps
{
/** Runs a program body and turns any exception into "<name>: error: ..." on stderr and a
 *  non-zero exit code (2: command line, 1: anything else). */
int run_program(const std::string& name, const std::function<int()>& body);
}  // namespace hmcl::apps
