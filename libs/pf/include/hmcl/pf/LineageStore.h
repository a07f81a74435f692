// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/kernels/kernels.h>
#include <mrpt/math/TPose3D.h>
#include <mrpt/poses/CPose3D.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace hmcl::pf
{
/** The particles' trajectory ancestry X*_k in one pooled array: every step appends one node
 *  per particle (its pose and the index of its parent node); resampled copies share their
 *  parent's index, so their past is stored once. Nodes no particle reaches any more are
 *  dropped by collect(), which the filter runs when the pool has grown by half: memory grows with
 *  the distinct ancestry (the particles plus the coalesced trunk, about one node per step),
 *  not with particles x steps, and no step allocates per particle.
 *
 *  Poses are stored in single precision, the rotation as a unit quaternion (36 bytes a
 *  node): 0.1 mm at 1 km. */
class LineageStore
{
 public:
  using Id = uint32_t;
  static constexpr Id kNone = 0xffffffffu;

  struct Node
  {
    float x, y, z, qw, qx, qy, qz;
    Id parent;
    uint32_t step;
  };

  void clear();
  /** Appends a node; returns its id. */
  Id add(const mrpt::poses::CPose3D& pose, uint32_t step, Id parent);
  /** Appends n nodes at once (ids size() .. size() + n - 1, in order); then set(i, ...)
   *  fills them, from any thread. Returns the first id. */
  Id grow(std::size_t n);
  void set(Id id, const mrpt::poses::CPose3D& pose, uint32_t step, Id parent);
  /** The same from a position and a unit quaternion (w, x, y, z). */
  void set(Id id, double x, double y, double z, double qw, double qx, double qy, double qz,
           uint32_t step, Id parent)
  {
    m_nodes[id] = {float(x),  float(y),  float(z), float(qw), float(qx),
                   float(qy), float(qz), parent,   step};
  }
  void reserve(std::size_t n) { m_nodes.reserve(n); }
  /** Makes the pool's allocation max(n, size()) nodes, within 25 % (gives memory back). */
  void setCapacity(std::size_t n);

  /** Keeps only the nodes reachable from the ids `live[0..n)` (rewritten in place to the
   *  new indices). Returns the number of nodes kept. (A fixed lag is LineageWindow's.) */
  std::size_t collect(Id* live, std::size_t n);

  /** Poses from the root to `leaf` (oldest first). */
  std::vector<mrpt::math::TPose3D> trace(Id leaf) const;

  std::size_t size() const { return m_nodes.size(); }
  std::size_t capacityBytes() const { return m_nodes.capacity() * sizeof(Node); }
  const Node& node(Id i) const { return m_nodes[i]; }
  /** Nodes at the last collection (the filter collects when size() exceeds 1.5 times this,
   *  or this plus 4 x the particle count if more). */
  std::size_t keptAtLastCollect() const { return m_kept; }

 private:
  std::vector<Node> m_nodes;
  std::vector<Id> m_remap;  // scratch of collect(), kept to avoid reallocating
  std::size_t m_kept = 0;
};
/** Fixed-lag ancestry in a ring of `lag` steps (plus one slot for the step being written):
 *  each step stores every particle's pose and
 *  the index of its parent at the step before (the particle it was resampled from, itself
 *  otherwise). A step leaving the ring is kept only along the trunk: the ancestor, at that
 *  step, of the then most likely particle (one pose per step). Memory is (lag + 1) x
 *  particles x 32 bytes plus 32 bytes a step, fixed once the ring is full, and a step costs
 *  one sequential write of the particles' nodes: no collection. */
class LineageWindow
{
 public:
  struct Node
  {
    float x, y, z, qw, qx, qy, qz;
    uint32_t parent;  ///< index in the previous step's slot
  };
  /** Empties the ring; it will hold `lag` >= 1 steps of n particles (lag + 1 slots),
   *  allocated (and touched) here, so that no step allocates or page-faults; a ring of that
   *  shape already is kept (and not touched again). */
  void reset(std::size_t lag, std::size_t n);
  /** The slot for a new step of n particles, to be filled by the caller (from any thread)
   *  before commit(); the steps already held stay readable meanwhile. */
  Node* open(std::size_t n);
  /** The opened step becomes the newest. When the ring was full, the oldest step first goes
   *  to the trunk, along the ancestry of the new step's particle `best`. `ownParents`: every
   *  particle of the opened step is its own parent (no resampling since the step before),
   *  which the walk back along an ancestry then skips (it only follows the steps that
   *  resampled, instead of one dependent load per step held). */
  void commit(std::size_t best, bool ownParents = false);
  /** Poses from the first step to the newest, along the ancestry of particle i. */
  std::vector<mrpt::math::TPose3D> trace(std::size_t i) const;
  std::size_t steps() const { return m_trunk.size() + m_count; }
  std::size_t nodes() const;
  std::size_t capacityBytes() const;
  std::size_t lag() const { return m_slots.size() - 1; }

 private:
  std::vector<hmcl::kernels::AlignedVector<Node>> m_slots;
  std::vector<uint8_t> m_ownParents;      ///< per slot: every node's parent is its own index
  std::size_t m_newest = 0, m_count = 0;  ///< ring position of the newest step; steps held
  std::vector<Node> m_trunk;
  std::size_t slotIndex(std::size_t age) const  ///< age 0 = newest
  {
    return (m_newest + m_slots.size() - age) % m_slots.size();
  }
  const hmcl::kernels::AlignedVector<Node>& slot(std::size_t age) const
  {
    return m_slots[slotIndex(age)];
  }
  /** The slot after the newest: free, since at most lag() = slots - 1 steps are held. */
  std::size_t spare() const { return (m_newest + 1) % m_slots.size(); }
};

}  // namespace hmcl::pf
