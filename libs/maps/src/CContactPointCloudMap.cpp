// SPDX-License-Identifier: BSD-3-Clause
#include <dynamicEDT3D/dynamicEDTOctomap.h>
#include <hmcl/common/ini.h>
#include <hmcl/maps/CContactPointCloudMap.h>
#include <hmcl/maps/mapgen.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/opengl/CPointCloud.h>
#include <mrpt/opengl/CSetOfObjects.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>
#include <mrpt/system/string_utils.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace hmcl::maps
{
IMPLEMENTS_SERIALIZABLE(CContactPointCloudMap, mrpt::maps::CMetricMap, hmcl::maps)

MAP_DEFINITION_REGISTER("hmcl::maps::CContactPointCloudMap,contactPointCloudMap",
                        hmcl::maps::CContactPointCloudMap)

namespace
{
constexpr double kInvSqrt2Pi = 0.39894228040143267794;

NearestPointStructure parseStructure(const std::string& s, const std::string& where)
{
  if (s == "kdtree") return NearestPointStructure::KdTree;
  if (s == "distance_field") return NearestPointStructure::DistanceField;
  throw std::runtime_error(where + ": key 'structure' must be kdtree or distance_field, not '" + s +
                           "'");
}
}  // namespace

// --- likelihood options ------------------------------------------------------------------
void TPointCloudLikelihoodOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                                      const std::string& s)
{
  hmcl::common::checkKnownKeys(c, s, {"sigma_z", "rho", "contacts"});
  sigma_z = hmcl::common::readDoubleInRange(c, s, "sigma_z", sigma_z, 1e-6, 10.0);
  rho = hmcl::common::readDoubleInRange(c, s, "rho", rho, 0.0, 1e9);
  contacts =
      parseContactSelection(c.read_string(s, "contacts", toString(contacts)),
                            "file " + hmcl::common::configFileName(c) + ", section [" + s + "]");
}

void TPointCloudLikelihoodOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  sigma_z  = " << sigma_z << " m\n  rho      = " << rho
    << " 1/m\n  contacts = " << toString(contacts) << "\n";
}

double TPointCloudLikelihoodOptions::contactLikelihood(double d) const
{
  const double u = d / sigma_z;
  return std::max(rho, kInvSqrt2Pi / sigma_z * std::exp(-0.5 * u * u));
}

// --- map definition ------------------------------------------------------------------------
CContactPointCloudMap::TMapDefinition::TMapDefinition() = default;

void CContactPointCloudMap::TMapDefinition::loadFromConfigFile_map_specific(
    const mrpt::config::CConfigFileBase& src, const std::string& prefix)
{
  const std::string sc = prefix + "_creationOpts";
  const std::string where = "file " + hmcl::common::configFileName(src) + ", section [" + sc + "]";
  hmcl::common::checkKnownKeys(
      src, sc,
      {"file", "structure", "field_resolution", "field_max_distance", "enableSaveAs3DObject",
       "enableObservationLikelihood", "enableObservationInsertion"});
  hmcl::common::requireKey(src, sc, "file");
  file =
      hmcl::common::resolvePath(hmcl::common::configBaseDir(src), src.read_string(sc, "file", ""));
  structure = parseStructure(src.read_string(sc, "structure", "kdtree"), where);
  field_resolution =
      hmcl::common::readDoubleInRange(src, sc, "field_resolution", field_resolution, 1e-3, 1.0);
  field_max_distance = hmcl::common::readDoubleInRange(src, sc, "field_max_distance",
                                                       field_max_distance, 1e-3, 10.0);
  likelihoodOpts.loadFromConfigFile(src, prefix + "_likelihoodOpts");
}

void CContactPointCloudMap::TMapDefinition::dumpToTextStream_map_specific(std::ostream& o) const
{
  o << "  file               = " << file << "\n  structure          = "
    << (structure == NearestPointStructure::KdTree ? "kdtree" : "distance_field") << "\n";
  likelihoodOpts.dumpToTextStream(o);
}

mrpt::maps::CMetricMap* CContactPointCloudMap::internal_CreateFromMapDefinition(
    const mrpt::maps::TMetricMapInitializer& def_)
{
  const auto& def = dynamic_cast<const CContactPointCloudMap::TMapDefinition&>(def_);
  auto m = std::make_unique<CContactPointCloudMap>();
  m->likelihoodOptions = def.likelihoodOpts;
  m->loadFromFile(def.file, def.structure, def.field_resolution, def.field_max_distance);
  return m.release();
}

// --- distance field ------------------------------------------------------------------------
struct CContactPointCloudMap::Field
{
  std::unique_ptr<octomap::OcTree> tree;
  std::unique_ptr<DynamicEDTOctomap> edt;
  float maxDist = 0.5f;
};

CContactPointCloudMap::CContactPointCloudMap() = default;
CContactPointCloudMap::~CContactPointCloudMap() = default;

void CContactPointCloudMap::setPoints(const mrpt::maps::CSimplePointsMap& pts,
                                      NearestPointStructure s, double fieldResolution,
                                      double fieldMaxDistance)
{
  if (pts.empty()) throw std::runtime_error("CContactPointCloudMap: the point cloud is empty");
  m_points = pts;
  m_structure = s;
  m_fieldRes = fieldResolution;
  m_fieldMax = fieldMaxDistance;
  rebuild();
}

void CContactPointCloudMap::rebuild()
{
  m_field.reset();
  if (m_points.empty()) return;
  if (m_structure == NearestPointStructure::KdTree)
  {
    float x, y, z, d2;
    m_points.kdTreeClosestPoint3D(0, 0, 0, x, y, z, d2);  // builds the tree now, not mid-run
    return;
  }
  if (!(m_fieldRes >= 1e-3 && m_fieldRes <= 1.0) || !(m_fieldMax >= 1e-3 && m_fieldMax <= 10.0))
    throw std::runtime_error("CContactPointCloudMap: distance field resolution " +
                             std::to_string(m_fieldRes) + " m or maximum distance " +
                             std::to_string(m_fieldMax) + " m outside [0.001, 1] / [0.001, 10]");
  const auto& xs = m_points.getPointsBufferRef_x();
  const auto& ys = m_points.getPointsBufferRef_y();
  const auto& zs = m_points.getPointsBufferRef_z();
  // OctoMap addresses 2^15 voxels either side of the origin, and dynamicEDT3D allocates
  // every voxel of the cloud's box (about 24 bytes each)
  const double reach = m_fieldRes * 32767 - m_fieldMax - m_fieldRes;
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  for (std::size_t i = 0; i < xs.size(); ++i)
  {
    const float p[3] = {xs[i], ys[i], zs[i]};
    for (int k = 0; k < 3; ++k)
    {
      if (!(std::abs(double(p[k])) <= reach))
        throw std::runtime_error("CContactPointCloudMap: point " + std::to_string(i) +
                                 " lies beyond the distance field's reach of +-" +
                                 std::to_string(reach) + " m at resolution " +
                                 std::to_string(m_fieldRes) +
                                 " m (use structure = kdtree, or a coarser field_resolution)");
      lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    }
  }
  double voxels = 1;
  for (int k = 0; k < 3; ++k) voxels *= (double(hi[k]) - lo[k] + 2 * m_fieldMax) / m_fieldRes + 1;
  constexpr double kMaxVoxels = double(1 << 26);
  if (voxels > kMaxVoxels)
    throw std::runtime_error(
        "CContactPointCloudMap: the distance field over the cloud's box would "
        "hold " +
        std::to_string(voxels) +
        " voxels, more than 2^26 (use "
        "structure = kdtree, or a coarser field_resolution)");
  auto f = std::make_shared<Field>();
  f->tree = std::make_unique<octomap::OcTree>(m_fieldRes);
  for (std::size_t i = 0; i < xs.size(); ++i)
    f->tree->updateNode(octomap::point3d(xs[i], ys[i], zs[i]), true);
  const float m = float(m_fieldMax);
  f->maxDist = m;
  f->edt = std::make_unique<DynamicEDTOctomap>(
      m, f->tree.get(), octomap::point3d(lo[0] - m, lo[1] - m, lo[2] - m),
      octomap::point3d(hi[0] + m, hi[1] + m, hi[2] + m), false);
  f->edt->update();
  m_field = f;
}

void CContactPointCloudMap::loadFromFile(const std::string& file, NearestPointStructure s,
                                         double fieldResolution, double fieldMaxDistance)
{
  mrpt::maps::CSimplePointsMap pts;
  try
  {
    pts = loadCloud(file);
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error(std::string("CContactPointCloudMap: ") + e.what());
  }
  try
  {
    setPoints(pts, s, fieldResolution, fieldMaxDistance);
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error("'" + file + "': " + e.what());
  }
}

double CContactPointCloudMap::nearestDistance(double x, double y, double z) const
{
  if (m_structure == NearestPointStructure::DistanceField && m_field)
  {
    const float d = m_field->edt->getDistance(octomap::point3d(float(x), float(y), float(z)));
    return d < 0 ? double(m_field->maxDist) : double(d);
  }
  if (m_points.empty()) return 1e9;
  float d2;
  m_points.kdTreeClosestPoint3D(float(x), float(y), float(z), d2);
  return std::sqrt(double(d2));
}

double CContactPointCloudMap::footContactsLogLikelihood(
    const hmcl::obs::CObservationFootContacts& o, const mrpt::poses::CPose3D& pose) const
{
  double l = 0;
  for (const auto& f : o.feet)
  {
    if (!selects(likelihoodOptions.contacts, f)) continue;
    double gx, gy, gz;
    pose.composePoint(f.position.x, f.position.y, f.position.z, gx, gy, gz);
    l += std::log(likelihoodOptions.contactLikelihood(nearestDistance(gx, gy, gz)));
  }
  return l;
}

bool CContactPointCloudMap::internal_canComputeObservationLikelihood(
    const mrpt::obs::CObservation& obs) const
{
  return IS_CLASS(obs, hmcl::obs::CObservationFootContacts);
}

double CContactPointCloudMap::internal_computeObservationLikelihood(
    const mrpt::obs::CObservation& obs, const mrpt::poses::CPose3D& takenFrom) const
{
  if (!IS_CLASS(obs, hmcl::obs::CObservationFootContacts)) return 0.0;
  return footContactsLogLikelihood(static_cast<const hmcl::obs::CObservationFootContacts&>(obs),
                                   takenFrom);
}

void CContactPointCloudMap::internal_clear()
{
  m_points.clear();
  m_field.reset();
}

void CContactPointCloudMap::saveMetricMapRepresentationToFile(const std::string& prefix) const
{
  m_points.save3D_to_text_file(prefix + ".txt");
}

std::string CContactPointCloudMap::asString() const
{
  std::ostringstream s;
  s << "CContactPointCloudMap: " << m_points.size() << " points, "
    << (m_structure == NearestPointStructure::KdTree ? "k-d tree" : "distance field");
  return s.str();
}

void CContactPointCloudMap::getVisualizationInto(mrpt::opengl::CSetOfObjects& o) const
{
  if (!genericMapParams.enableSaveAs3DObject) return;
  auto pc = mrpt::opengl::CPointCloud::Create();
  pc->loadFromPointsMap(&m_points);
  pc->setColor(0.95, 0.95, 0.95);
  pc->setPointSize(2.0f);
  o.insert(pc);
}

uint8_t CContactPointCloudMap::serializeGetVersion() const
{
  return 0;
}

void CContactPointCloudMap::serializeTo(mrpt::serialization::CArchive& out) const
{
  out << genericMapParams << m_points << uint8_t(m_structure) << m_fieldRes << m_fieldMax;
  out << likelihoodOptions.sigma_z << likelihoodOptions.rho << uint8_t(likelihoodOptions.contacts);
}

void CContactPointCloudMap::serializeFrom(mrpt::serialization::CArchive& in, uint8_t version)
{
  switch (version)
  {
    case 0:
    {
      uint8_t s, sel;
      in >> genericMapParams >> m_points >> s >> m_fieldRes >> m_fieldMax;
      in >> likelihoodOptions.sigma_z >> likelihoodOptions.rho >> sel;
      if (s > 1 || sel > 2) throw std::runtime_error("CContactPointCloudMap: corrupt archive");
      m_structure = NearestPointStructure(s);
      likelihoodOptions.contacts = ContactSelection(sel);
      rebuild();
    }
    break;
    default:
      MRPT_THROW_UNKNOWN_SERIALIZATION_VERSION(version);
  }
}

}  // namespace hmcl::maps
