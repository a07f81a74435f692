// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/hwdrivers/protocol.h>

#include <vector>

namespace hmcl::fuzz
{
/** A short walk as a robot streams it (doc/protocol.md): `n` STATE datagrams at 100 Hz in
 *  which the left front foot lifts off and touches down again with a valid F/T signal, a
 *  MOCAP datagram every tenth, on stream `streamId` from sequence number `seq0`. */
std::vector<hmcl::hwdrivers::protocol::Message> walkMessages(std::size_t n, uint32_t streamId,
                                                             uint32_t seq0);
}  // namespace hmcl::fuzz
