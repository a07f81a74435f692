// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/config/CConfigFileBase.h>
#include <mrpt/maps/CMultiMetricMap.h>

#include <iosfwd>
#include <string>

namespace hmcl::maps
{
/** Builds the prior maps declared in `section` ([MAPS]) exactly as MRPT apps do
 *  (TSetOfMetricMapInitializers + CMultiMetricMap), but strictly: an unknown
 *  `<name>_count` key, an empty declaration or a map that fails to load is an error
 *  naming the file and section. Prints the definitions to `log` if given. */
mrpt::maps::CMultiMetricMap::Ptr load_maps(const mrpt::config::CConfigFileBase& cfg,
                                           const std::string& section = "MAPS",
                                           std::ostream* log = nullptr);
}  // namespace hmcl::maps
