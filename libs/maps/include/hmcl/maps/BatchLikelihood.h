// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/kernels/kernels.h>
#include <mrpt/obs/CObservation.h>

#include <cstddef>
#include <memory>

namespace hmcl::maps
{
/** Many particle poses as a structure of arrays: positions and rotation matrices
 *  (R[3 r + c][i] is row r, column c of pose i). */
using TPoseBatch = hmcl::kernels::TPoseBatch;

/** The fast path beside MRPT's per-pose `computeObservationLikelihood`: one observation is
 *  prepared once (a step: the feet in the base frame, the class weights), then weighs chunk
 *  after chunk of poses over contiguous data, with no virtual call, allocation or CPose3D
 *  per pose. Both paths give the same values (tests). */
class IBatchLikelihood
{
 public:
  /** One observation's likelihood, ready to weigh poses; `addLogLikelihood` may be called
   *  from several threads at once. It refers to the map and the observation, which must
   *  outlive it. */
  class Batch
  {
   public:
    virtual ~Batch() = default;
    /** out[i] += log p(obs | pose i) for i < poses.n. */
    virtual void addLogLikelihood(const TPoseBatch& poses, double* out) const = 0;
  };

  /** Where the poses a batch will weigh stand: base positions within [x0, x1] x [y0, y1]
   *  (a filter's predicted cloud). */
  struct TPoseRegion
  {
    double x0, x1, y0, y1;
  };

  virtual ~IBatchLikelihood() = default;
  /** The observation prepared for weighing, or nullptr for one this map does not weigh. */
  virtual std::unique_ptr<const Batch> prepareBatch(const mrpt::obs::CObservation& obs) const = 0;
  /** prepareBatch for poses within `region` only (weighing others gives undefined
   *  values): a tiled map then reads a dense window of the region. */
  virtual std::unique_ptr<const Batch> prepareBatchIn(const mrpt::obs::CObservation& obs,
                                                      const TPoseRegion& region) const
  {
    (void)region;
    return prepareBatch(obs);
  }

  /** prepareBatch, then one batch: out[i] += log p(obs | pose i) for i < poses.n. Returns
   *  false (adding nothing) for an observation this map does not weigh. */
  bool addLogLikelihoodBatch(const mrpt::obs::CObservation& obs, const TPoseBatch& poses,
                             double* out) const
  {
    const auto b = prepareBatch(obs);
    if (b) b->addLogLikelihood(poses, out);
    return bool(b);
  }

 protected:
  /** A batch adding `c` to every pose. */
  static std::unique_ptr<const Batch> constantBatch(double c);
};
}  // namespace hmcl::maps
