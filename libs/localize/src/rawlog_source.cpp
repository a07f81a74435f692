// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/obs/rawlog_entry.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <ostream>
#include <stdexcept>

namespace hmcl::localize
{

std::vector<RawlogStep> read_rawlog(const std::string& file, std::ostream* log)
{
  if (!mrpt::system::fileExists(file)) throw std::runtime_error("rawlog '" + file + "' not found");
  mrpt::io::CFileGZInputStream file_in;
  if (!file_in.open(file)) throw std::runtime_error("cannot open rawlog '" + file + "'");
  hmcl::obs::CPeekableStream in(file_in);
  std::vector<RawlogStep> steps;
  mrpt::obs::CActionCollection::Ptr pending;
  std::size_t entry = 0;
  // MRPT's rawlog-grabber starts a file with an empty sensory frame and never writes the
  // frame of its last action
  bool grabberLayout = false;
  for (;;)
  {
    mrpt::serialization::CSerializable::Ptr obj;
    try
    {
      if (!hmcl::obs::readRawlogEntry(in, obj)) break;  // a clean end of file
    }
    catch (const std::exception& e)
    {
      const std::string why = hmcl::common::errorMessage(e);
      const bool unregistered = why.find("not registered") != std::string::npos;
      throw std::runtime_error("rawlog '" + file + "': cannot read entry " + std::to_string(entry) +
                               " (after " + std::to_string(steps.size()) + " complete steps): " +
                               (unregistered
                                    ? "unknown object class (is a plugin library missing?): "
                                    : "truncated or corrupt file: ") +
                               why);
    }
    ++entry;
    if (auto a = std::dynamic_pointer_cast<mrpt::obs::CActionCollection>(obj))
    {
      if (pending)
        throw std::runtime_error("rawlog '" + file + "': entry " + std::to_string(entry - 1) +
                                 ": two action collections in a row");
      pending = a;
    }
    else if (auto sf = std::dynamic_pointer_cast<mrpt::obs::CSensoryFrame>(obj))
    {
      if (entry == 1 && sf->size() == 0)
      {
        grabberLayout = true;
        continue;
      }
      steps.push_back({pending, sf});
      pending.reset();
    }
    else if (std::dynamic_pointer_cast<mrpt::obs::CObservation>(obj))
      throw std::runtime_error("rawlog '" + file + "': entry " + std::to_string(entry - 1) +
                               " is a bare observation; haptic-mcl reads the actions + "
                               "sensory-frame rawlog format");
    else
      throw std::runtime_error("rawlog '" + file + "': entry " + std::to_string(entry - 1) +
                               " has unexpected class " + obj->GetRuntimeClass()->className);
  }
  if (pending && grabberLayout)
  {
    if (log)
      *log << "  rawlog '" << file
           << "' (written by rawlog-grabber): its last odometry increment has no sensory "
              "frame (the grabber does not write it) and is not used\n";
  }
  else if (pending)
    throw std::runtime_error("rawlog '" + file +
                             "': truncated: the last action collection has "
                             "no sensory frame");
  if (steps.empty()) throw std::runtime_error("rawlog '" + file + "' holds no steps");
  return steps;
}

mrpt::obs::CObservationRobotPose::Ptr find_pose(const mrpt::obs::CSensoryFrame& sf,
                                                const std::string& label)
{
  for (const auto& o : sf)
    if (auto p = std::dynamic_pointer_cast<mrpt::obs::CObservationRobotPose>(o))
      if (p->sensorLabel == label) return p;
  return nullptr;
}

std::optional<mrpt::poses::CPose3D> take_ground_truth(mrpt::obs::CSensoryFrame& sf)
{
  const auto truth = find_pose(sf, "ground_truth");
  if (!truth) return std::nullopt;
  sf.eraseByLabel("ground_truth");
  return truth->pose.mean;
}

void validate_step(const RawlogStep& s, const std::string& file, std::size_t k)
{
  const std::string where = "rawlog '" + file + "', step " + std::to_string(k) + ": ";
  if (s.acts)
    if (auto a = s.acts->getActionByClass<mrpt::obs::CActionRobotMovement3D>())
    {
      const auto& m = a->poseChange.mean;
      for (double v : {m.x(), m.y(), m.z(), m.yaw(), m.pitch(), m.roll()})
        if (!std::isfinite(v)) throw std::runtime_error(where + "non-finite odometry increment");
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
          if (!std::isfinite(a->poseChange.cov(i, j)))
            throw std::runtime_error(where + "non-finite odometry covariance");
      for (int i = 0; i < 6; ++i)
        if (a->poseChange.cov(i, i) < 0)
          throw std::runtime_error(where + "negative odometry variance");
    }
  for (const auto& o : *s.sf)
  {
    try
    {
      if (auto fc = std::dynamic_pointer_cast<hmcl::obs::CObservationFootContacts>(o))
        fc->validate();
      else if (auto tc = std::dynamic_pointer_cast<hmcl::obs::CObservationTerrainClass>(o))
        tc->validate();
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error(where + e.what());
    }
  }
}

}  // namespace hmcl::localize
