// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/kernels/kernels.h>
#include <mrpt/maps/CMetricMap.h>
#include <mrpt/obs/CObservation.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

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

using TPoseRegion = IBatchLikelihood::TPoseRegion;

/** A floor map whose foot-height likelihood a filter can marginalize in closed form over
 *  each particle's vertical components (z, roll, pitch): a Kalman step on the linearized
 *  foot heights (hmcl::kernels::verticalUpdate) instead of sampling them. */
class IVerticalLikelihood
{
 public:
  virtual ~IVerticalLikelihood() = default;
  /** Whether the map constrains the vertical components at all (it has heights and its
   *  height likelihood is in use). */
  virtual bool weighsVertical() const = 0;
  /** The update's inputs for one observation: the height model and the feet. */
  struct TVertical
  {
    hmcl::kernels::TVerticalParams params;  ///< all but Q and pw, which are the filter's
    std::shared_ptr<const void> hold;       ///< keeps params.grid alive
  };
  /** The vertical update for `obs`, for poses within `region` (nullptr: anywhere); nullopt
   *  for an observation the map does not weigh in closed form. Whatever it returns replaces
   *  the observation's likelihood from this map's prepareBatch: the filter weighs `obs` on
   *  this map through the vertical update only. */
  virtual std::optional<TVertical> prepareVertical(const mrpt::obs::CObservation& obs,
                                                   const TPoseRegion* region) const = 0;
  /** The floor's height at (x, y); false where the map does not know it. */
  virtual bool floorHeight(double x, double y, double& z) const = 0;
};

/** A map that proposes where a robot could stand, given one observation: new particles
 *  for a global start or for recovery (augmented MCL's injection), weighed afterwards by
 *  the observation's full likelihood with importance weights L / q. */
class IPoseSampler
{
 public:
  virtual ~IPoseSampler() = default;
  /** The x-y box where the map knows anything (empty map: x0 > x1). */
  virtual TPoseRegion extent() const = 0;
  /** Draws n base poses (x, y, yaw) within `region` from the map's proposal for `obs` and
   *  writes log q, the proposal's log-density per m^2 and radian, of each; returns false
   *  (drawing nothing) for an observation the map proposes nothing from. Deterministic
   *  in `seed`. */
  virtual bool samplePoses(const mrpt::obs::CObservation& obs, const TPoseRegion& region,
                           std::size_t n, uint64_t seed, double* x, double* y, double* yaw,
                           double* logq) const = 0;
};

/** The maps behind one CMetricMap (itself, or each map of a CMultiMetricMap) with the
 *  interfaces each implements, so a filter needs no map type. */
struct TMapSet
{
  struct Entry
  {
    const mrpt::maps::CMetricMap* map;
    const IBatchLikelihood* batch;  ///< or nullptr: pose by pose
    const IPoseSampler* sampler;    ///< or nullptr
  };
  std::vector<Entry> maps;
  /** The first map that weighs the vertical components (or nullptr), and its entry. */
  const IVerticalLikelihood* vertical = nullptr;
  const mrpt::maps::CMetricMap* verticalMap = nullptr;
  /** Union of the samplers' extents (x0 > x1 when none). */
  TPoseRegion extent() const;
};
TMapSet mapSet(const mrpt::maps::CMetricMap* map);

}  // namespace hmcl::maps
