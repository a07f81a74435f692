// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/kernels/kernels.h>
#include <mrpt/obs/CObservation.h>

#include <cstddef>

namespace hmcl::maps
{
/** Many particle poses as a structure of arrays: positions and rotation matrices
 *  (R[3 r + c][i] is row r, column c of pose i). */
using TPoseBatch = hmcl::kernels::TPoseBatch;

/** The fast path beside MRPT's per-pose `computeObservationLikelihood`: one call weighs
 *  every pose for one observation, over contiguous data, with no virtual call, allocation
 *  or CPose3D per pose. Both paths give the same values (tests). */
class IBatchLikelihood
{
 public:
  virtual ~IBatchLikelihood() = default;
  /** out[i] += log p(obs | pose i) for i < poses.n. Returns false (adding nothing) for an
   *  observation this map does not weigh. */
  virtual bool addLogLikelihoodBatch(const mrpt::obs::CObservation& obs, const TPoseBatch& poses,
                                     double* out) const = 0;
};
}  // namespace hmcl::maps
