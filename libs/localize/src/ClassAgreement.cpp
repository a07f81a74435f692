// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/localize/ClassAgreement.h>
#include <hmcl/obs/CObservationTerrainClass.h>

namespace hmcl::localize
{
void ClassAgreement::add(const mrpt::obs::CSensoryFrame& sf,
                         const std::optional<mrpt::poses::CPose3D>& truth)
{
  if (!m_map || !truth) return;
  const auto tc = sf.getObservationByClass<hmcl::obs::CObservationTerrainClass>();
  if (!tc) return;
  for (std::size_t f = 0; f < hmcl::obs::kNumFeet; ++f)
  {
    const int c = tc->argmax(f);
    if (c < 0) continue;
    const auto& q = tc->footPositions[f];
    const auto w = truth->composePoint(mrpt::math::TPoint3D(q.x, q.y, q.z));
    const int cell = m_map->classAt(w.x, w.y);
    if (cell < 0) continue;
    ++m_checked;
    m_agreeing += m_map->classes()[std::size_t(cell)] == tc->classNames[std::size_t(c)];
  }
}

}  // namespace hmcl::localize
