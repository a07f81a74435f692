// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/pf/CHapticPF.h>
#include <mrpt/maps/CMetricMap.h>
#include <mrpt/obs/CSensoryFrame.h>

#include <string>

namespace hmcl::apps
{
/** Renders the particle cloud over the map, headless (MRPT CFBORender), to a PNG: each
 *  particle coloured by its normalized likelihood for `sf` with the jet colormap (dark
 *  blue = lowest, dark red = highest; paper Fig. 7), the true pose (if known) as a green
 *  sphere. The camera looks at the particles' mean from behind and above. */
void render_snapshot(const std::string& png, const mrpt::maps::CMetricMap& map,
                     const hmcl::pf::CHapticPF& pdf, const mrpt::obs::CSensoryFrame& sf,
                     const mrpt::poses::CPose3D* truth, const std::string& title);
}  // namespace hmcl::apps
