// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/obs/registration.h>
#include <mrpt/core/initializer.h>
#include <mrpt/rtti/CObject.h>

namespace hmcl::obs
{
void registerAllClasses()
{
  mrpt::rtti::registerClass(CLASS_ID(CObservationFootContacts));
  mrpt::rtti::registerClass(CLASS_ID(CObservationTerrainClass));
}
}  // namespace hmcl::obs

MRPT_INITIALIZER(hmcl_obs_register)
{
  hmcl::obs::registerAllClasses();
}
