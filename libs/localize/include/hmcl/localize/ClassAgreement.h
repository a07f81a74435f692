// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/maps/CTerrainClassGridMap.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3D.h>

#include <cstddef>
#include <optional>

namespace hmcl::localize
{
/** A diagnostic of the terrain classes a run's steps carry: how often a foot's most likely
 *  class is the class map's under the true foot (the ground truth places the foot). */
class ClassAgreement
{
 public:
  /** `map`: the class map of the run (nullptr: none, nothing is counted). */
  explicit ClassAgreement(const hmcl::maps::CTerrainClassGridMap* map) : m_map(map) {}
  /** Counts the feet of `sf`'s class observation that fall on a classified cell. */
  void add(const mrpt::obs::CSensoryFrame& sf, const std::optional<mrpt::poses::CPose3D>& truth);
  std::size_t checked() const { return m_checked; }
  std::size_t agreeing() const { return m_agreeing; }

 private:
  const hmcl::maps::CTerrainClassGridMap* m_map;
  std::size_t m_checked = 0, m_agreeing = 0;
};

}  // namespace hmcl::localize
