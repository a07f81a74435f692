// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/localize/LocalizeConfig.h>
#include <hmcl/localize/LocalizeResult.h>

namespace hmcl::localize
{
/** The run's ATE against its ground truth (res.ate): of the estimate, the best trajectory
 *  and the odometry, over the whole run and inside each region of `ev`
 *  ("estimate@<region>"); with `ev`'s target, where the foot lands that the final estimate
 *  sends to it (res.target_error). Nothing without ground truth. */
void evaluate(TLocalizeResult& res, const TEvaluationOptions& ev);

}  // namespace hmcl::localize
