// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/hwdrivers/CQuadrupedStateSensor.h>
#include <mrpt/core/initializer.h>

// Loading libhmcl_hwdrivers.so (rawlog-grabber -p) registers the driver under its class
// name, for `driver = CQuadrupedStateSensor` in a grabber ini.
MRPT_INITIALIZER(hmcl_hwdrivers_register)
{
  hmcl::hwdrivers::CQuadrupedStateSensor::doRegister();
}
