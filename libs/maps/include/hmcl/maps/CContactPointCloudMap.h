// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/maps/CElevationGridMap.h>
#include <mrpt/maps/CSimplePointsMap.h>

#include <memory>
#include <string>

namespace hmcl::maps
{
/** Nearest-point structure behind CContactPointCloudMap. */
enum class NearestPointStructure : uint8_t
{
  KdTree = 0,        ///< MRPT's k-d tree over the exact points (CSimplePointsMap)
  DistanceField = 1  ///< OctoMap + dynamicEDT3D distance field (voxel-quantized)
};

/** Options of the 3D contact likelihood (paper eqs. 4-5 with the rho floor). */
struct TPointCloudLikelihoodOptions : public mrpt::config::CLoadableOptions
{
  double sigma_z = 0.01;  ///< std of the contact-to-surface distance [m]
  double rho = 0.4432;    ///< per-contact likelihood floor [1/m] (N(3 sigma) for 1 cm)
  ContactSelection contacts = ContactSelection::Probe;  ///< which contacts this map weighs

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s) override;
  void dumpToTextStream(std::ostream& out) const override;
  double contactLikelihood(double distance) const;
};

/** Prior map M3: a 3D point cloud (e.g. a surveyed scan) that weighs foot contacts by
 *  the distance from each contact point to its nearest map point (paper eqs. 4-5).
 *
 *  \code
 *  [MAPS]
 *  contactPointCloudMap_count = 1
 *  [MAPS_contactPointCloudMap_00_creationOpts]
 *  file = room.ply          ; .ply (ASCII/binary), .txt (x y z per line) or .bin (MRPT)
 *  structure = kdtree       ; kdtree | distance_field
 *  [MAPS_contactPointCloudMap_00_likelihoodOpts]
 *  sigma_z = 0.01
 *  contacts = probe
 *  \endcode */
class CContactPointCloudMap : public mrpt::maps::CMetricMap
{
  DEFINE_SERIALIZABLE(CContactPointCloudMap, hmcl::maps)

 public:
  CContactPointCloudMap();
  ~CContactPointCloudMap() override;

  TPointCloudLikelihoodOptions likelihoodOptions;

  /** Replaces the cloud; builds the nearest-point structure. Throws on an empty cloud. */
  void setPoints(const mrpt::maps::CSimplePointsMap& pts,
                 NearestPointStructure s = NearestPointStructure::KdTree,
                 double fieldResolution = 0.01, double fieldMaxDistance = 0.5);
  /** Loads .ply, .txt or .bin (by extension); throws naming the file. */
  void loadFromFile(const std::string& file, NearestPointStructure s, double fieldResolution,
                    double fieldMaxDistance);
  const mrpt::maps::CSimplePointsMap& points() const { return m_points; }
  NearestPointStructure structure() const { return m_structure; }

  /** Distance [m] from (x, y, z) to the nearest map point (distance field: clamped at its
   *  max distance, and at that value outside its box). */
  double nearestDistance(double x, double y, double z) const;

  /** Sum over selected feet of log max(rho, N(d; 0, sigma_z)). */
  double footContactsLogLikelihood(const hmcl::obs::CObservationFootContacts& obs,
                                   const mrpt::poses::CPose3D& robotPose) const;

  bool isEmpty() const override { return m_points.empty(); }
  void saveMetricMapRepresentationToFile(const std::string& prefix) const override;
  std::string asString() const override;
  void getVisualizationInto(mrpt::opengl::CSetOfObjects& o) const override;

  MAP_DEFINITION_START(CContactPointCloudMap)
  std::string file;
  NearestPointStructure structure = NearestPointStructure::KdTree;
  double field_resolution = 0.01, field_max_distance = 0.5;
  TPointCloudLikelihoodOptions likelihoodOpts;
  MAP_DEFINITION_END(CContactPointCloudMap)

 private:
  mrpt::maps::CSimplePointsMap m_points;
  NearestPointStructure m_structure = NearestPointStructure::KdTree;
  double m_fieldRes = 0.01, m_fieldMax = 0.5;
  struct Field;
  std::shared_ptr<const Field> m_field;  // immutable once built: copies share it

  void rebuild();
  void internal_clear() override;
  bool internal_insertObservation(const mrpt::obs::CObservation&,
                                  const std::optional<const mrpt::poses::CPose3D>&) override
  {
    return false;
  }
  double internal_computeObservationLikelihood(
      const mrpt::obs::CObservation& obs, const mrpt::poses::CPose3D& takenFrom) const override;
  bool internal_canComputeObservationLikelihood(const mrpt::obs::CObservation& obs) const override;
};

}  // namespace hmcl::maps
