// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/pf/LineageStore.h>
#include <mrpt/math/CQuaternion.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <stdexcept>

namespace hmcl::pf
{
void LineageStore::clear()
{
  m_nodes.clear();
  m_kept = 0;
}

LineageStore::Id LineageStore::add(const mrpt::poses::CPose3D& p, uint32_t step, Id parent)
{
  const Id id = grow(1);
  set(id, p, step, parent);
  return id;
}

LineageStore::Id LineageStore::grow(std::size_t n)
{
  if (m_nodes.size() + n >= kNone - 1)
    throw std::length_error("LineageStore: more than 2^32 nodes");
  const Id first = Id(m_nodes.size());
  m_nodes.resize(m_nodes.size() + n);
  return first;
}

void LineageStore::set(Id id, const mrpt::poses::CPose3D& p, uint32_t step, Id parent)
{
  // rotation matrix -> quaternion (no angles: cheaper than yaw/pitch/roll)
  const Eigen::Quaterniond q(p.getRotationMatrix().asEigen());
  set(id, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), step, parent);
}

std::size_t LineageStore::collect(Id* live, std::size_t n)
{
  // Mark: walk up from every live node until an already-marked one (each node once).
  constexpr Id kDead = kNone, kMarked = kNone - 1;
  m_remap.assign(m_nodes.size(), kDead);
  for (std::size_t i = 0; i < n; ++i)
    for (Id k = live[i]; k != kNone && m_remap[k] == kDead; k = m_nodes[k].parent)
      m_remap[k] = kMarked;
  // Compact in place, keeping the order: a parent is always older (smaller index) than its
  // children, so it has been moved (and its new index known) before they are.
  Id next = 0;
  for (std::size_t k = 0; k < m_nodes.size(); ++k)
  {
    if (m_remap[k] == kDead) continue;
    Node nd = m_nodes[k];
    if (nd.parent != kNone) nd.parent = m_remap[nd.parent];
    m_nodes[next] = nd;
    m_remap[k] = next++;
  }
  m_nodes.resize(next);
  for (std::size_t i = 0; i < n; ++i)
  {
    Id& id = live[i];
    if (id != kNone) id = m_remap[id];
  }
  m_kept = next;
  return next;
}

void LineageStore::setCapacity(std::size_t n)
{
  n = std::max(n, m_nodes.size());
  const std::size_t cap = m_nodes.capacity();
  if (cap >= n && cap <= n + n / 4) return;  // close enough: no copy
  std::vector<Node> t;
  t.reserve(n);
  t.assign(m_nodes.begin(), m_nodes.end());
  m_nodes.swap(t);
}

std::vector<mrpt::math::TPose3D> LineageStore::trace(Id leaf) const
{
  std::vector<mrpt::math::TPose3D> out;
  for (Id k = leaf; k != kNone; k = m_nodes[k].parent)
  {
    const Node& n = m_nodes[k];
    const mrpt::poses::CPose3D p(mrpt::math::CQuaternionDouble(n.qw, n.qx, n.qy, n.qz), n.x, n.y,
                                 n.z);
    out.push_back(p.asTPose());
  }
  std::reverse(out.begin(), out.end());
  return out;
}
// --- LineageWindow ------------------------------------------------------------------------
void LineageWindow::reset(std::size_t lag, std::size_t n)
{
  m_slots.resize(std::max<std::size_t>(1, lag) + 1);
  // a ring already of this shape is reused as it is: every node is written before it is read
  for (auto& s : m_slots)
    if (s.size() != n) s.assign(n, Node{});
  m_ownParents.assign(m_slots.size(), 0);
  m_newest = m_slots.size() - 1;
  m_count = 0;
  m_trunk.clear();
}

LineageWindow::Node* LineageWindow::open(std::size_t n)
{
  auto& s = m_slots[spare()];
  s.resize(n);
  return s.data();
}

void LineageWindow::commit(std::size_t best, bool ownParents)
{
  const auto& opened = m_slots[spare()];
  m_ownParents[spare()] = ownParents ? 1 : 0;
  if (m_count == lag())
  {
    // the oldest step leaves the ring: keep the ancestor of `best` there (a step whose
    // particles are their own parents maps k to k)
    std::size_t k = ownParents ? best : opened[best].parent;
    for (std::size_t age = 0; age + 1 < m_count; ++age)
    {
      const std::size_t s = slotIndex(age);
      if (!m_ownParents[s]) k = m_slots[s][k].parent;
    }
    m_trunk.push_back(slot(m_count - 1)[k]);
    --m_count;
  }
  m_newest = spare();
  ++m_count;
}

std::vector<mrpt::math::TPose3D> LineageWindow::trace(std::size_t i) const
{
  std::vector<mrpt::math::TPose3D> out;
  out.reserve(steps());
  const auto pose = [](const Node& n)
  {
    return mrpt::poses::CPose3D(mrpt::math::CQuaternionDouble(n.qw, n.qx, n.qy, n.qz), n.x, n.y,
                                n.z)
        .asTPose();
  };
  for (const auto& n : m_trunk) out.push_back(pose(n));
  std::vector<mrpt::math::TPose3D> recent(m_count);
  std::size_t k = i;
  for (std::size_t age = 0; age < m_count; ++age)
  {
    const Node& n = slot(age)[k];
    recent[m_count - 1 - age] = pose(n);
    k = n.parent;
  }
  out.insert(out.end(), recent.begin(), recent.end());
  return out;
}

std::size_t LineageWindow::nodes() const
{
  std::size_t n = m_trunk.size();
  for (std::size_t a = 0; a < m_count; ++a) n += slot(a).size();
  return n;
}

std::size_t LineageWindow::capacityBytes() const
{
  std::size_t b = m_trunk.capacity() * sizeof(Node);
  for (const auto& s : m_slots) b += s.capacity() * sizeof(Node);
  return b;
}

}  // namespace hmcl::pf
