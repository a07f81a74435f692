// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/maps/CContactPointCloudMap.h>
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/maps/registration.h>
#include <hmcl/obs/registration.h>
#include <mrpt/core/initializer.h>

namespace hmcl::maps
{
void registerAllClasses()
{
  hmcl::obs::registerAllClasses();
  mrpt::rtti::registerClass(CLASS_ID(CElevationGridMap));
  mrpt::rtti::registerClass(CLASS_ID(CContactPointCloudMap));
  mrpt::rtti::registerClass(CLASS_ID(CTerrainClassGridMap));
}
}  // namespace hmcl::maps

MRPT_INITIALIZER(hmcl_maps_register)
{
  hmcl::maps::registerAllClasses();
}
