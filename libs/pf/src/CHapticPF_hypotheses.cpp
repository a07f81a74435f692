// SPDX-License-Identifier: BSD-3-Clause
// CHapticPF's modes' search (doc/filter.md, "Modes"): the connected groups of occupied
// (x, y, yaw) cells of the particle set.
#include <hmcl/pf/CHapticPF.h>
#include <mrpt/math/wrap2pi.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "OccupiedCells.h"

namespace hmcl::pf
{
std::vector<THypothesis> CHapticPF::hypotheses(const THypothesisOptions& o) const
{
  const std::size_t N = m_logw.size();
  std::vector<THypothesis> out;
  if (N == 0) return out;
  const double cxy = o.cell_xy;
  const long nyaw = std::max(1L, long(std::lround(360 / o.cell_yaw_deg)));
  const double cyaw = 2 * M_PI / double(nyaw);
  // the cells: cxy x cxy from the cloud's lowest x and y, nyaw sectors of yaw from -pi
  double xr[2], yr[2];
  cloudBox(xr, yr);
  const double x0 = xr[0], y0 = yr[0];
  const uint64_t nx = uint64_t((xr[1] - x0) / cxy) + 1, ny = uint64_t((yr[1] - y0) / cxy) + 1,
                 nt = uint64_t(nyaw);
  const double mx = largestLogW();
  // the particles searched: every stride-th
  const std::size_t stride =
      o.max_particles > 0 ? std::max<std::size_t>(1, (N + o.max_particles - 1) / o.max_particles)
                          : 1;
  const std::size_t S = (N + stride - 1) / stride;
  // pass 1, by chunks on the threads: each particle's weight, cell (none when its weight is
  // negligible) and offsets from the cell's centre (scratch that pass 1 writes whole: not
  // value-initialized)
  const std::unique_ptr<double[]> w(new double[S]), key(new double[S]), dx(new double[S]),
      dy(new double[S]), dt(new double[S]);
  hmcl::kernels::TModeGrid g;
  g.x0 = x0, g.y0 = y0, g.cxy = cxy, g.nx = nx, g.ny = ny, g.nt = nt;
  const long nc = long((S + kChunk - 1) / kChunk);
#pragma omp parallel num_threads(threads)
  {
    // a strided chunk's particles, gathered
    std::vector<hmcl::kernels::AlignedVector<double>> buf(
        stride > 1 ? kFields + 1 : 0, hmcl::kernels::AlignedVector<double>(kChunk));
#pragma omp for schedule(static)
    for (long c = 0; c < nc; ++c)
    {
      const std::size_t off = std::size_t(c) * kChunk, n = std::min(S - off, kChunk);
      double* f[kFields + 1];
      if (stride == 1)
      {
        // read only (TPoseSoA's pointers are the prediction's, to write)
        for (int k = 0; k < kFields; ++k) f[k] = const_cast<double*>(m_f[k].data()) + off;
        f[kFields] = const_cast<double*>(m_logw.data()) + off;
      }
      else
        for (int k = 0; k <= kFields; ++k)
        {
          f[k] = buf[std::size_t(k)].data();
          const double* src = k < kFields ? m_f[k].data() : m_logw.data();
          for (std::size_t j = 0; j < n; ++j) f[k][j] = src[(off + j) * stride];
        }
      const hmcl::kernels::TPoseSoA ps{f[0], f[1], f[2], f[3], f[4], f[5], f[6]};
      hmcl::kernels::modeCells(g, n, f[kFields], mx, 1e-12, ps, w.get() + off, key.get() + off,
                               dx.get() + off, dy.get() + off, dt.get() + off);
    }
  }
  const detail::OccupiedCells occ(key.get(), S, nx * ny * nt, threads);
  const std::size_t M = occ.size();
  // pass 2: per occupied cell, the weighted sums about its centre, accumulated in particle
  // order (each thread its share of the cells, so the sums do not depend on the thread count)
  struct Cell
  {
    double w = 0, dx = 0, dy = 0, dt = 0, dxx = 0, dyy = 0, dtt = 0, dxy = 0, dxt = 0, dyt = 0;
    std::size_t n = 0;
    long comp = -1;
  };
  std::vector<Cell> cells(M);
  const std::unique_ptr<uint32_t[]> cid(new uint32_t[S]);
  const long sl = long(S);
#pragma omp parallel num_threads(threads)
  {
#pragma omp for schedule(static)
    for (long j = 0; j < sl; ++j)
      cid[j] = key[j] < 0 ? detail::OccupiedCells::kAbsent : occ.find(uint64_t(key[j]));
#ifdef _OPENMP
    const std::size_t T = std::size_t(omp_get_num_threads()), t = std::size_t(omp_get_thread_num());
#else
    const std::size_t T = 1, t = 0;
#endif
    const uint32_t c0 = uint32_t(M * t / T), c1 = uint32_t(M * (t + 1) / T);
    for (std::size_t i = 0; i < S; ++i)
    {
      const uint32_t c = cid[i];
      if (c < c0 || c >= c1) continue;
      const double wi = w[i], a = dx[i], b = dy[i], d = dt[i];
      Cell& e = cells[c];
      e.w += wi, e.n++;
      e.dx += wi * a, e.dy += wi * b, e.dt += wi * d;
      e.dxx += wi * a * a, e.dyy += wi * b * b, e.dtt += wi * d * d;
      e.dxy += wi * a * b, e.dxt += wi * a * d, e.dyt += wi * b * d;
    }
  }
  const std::vector<uint64_t> keys = occ.keys();
  double total = 0;
  for (const auto& c : cells) total += c.w;
  // pass 3: connected components (26 neighbours, the yaw wrapping), in cell order, each
  // accumulated about its first cell's centre (the yaw unwrapped along the search)
  long nComp = 0;
  std::vector<std::pair<uint32_t, std::array<double, 3>>> stack;
  for (std::size_t first = 0; first < M; ++first)
  {
    if (cells[first].comp >= 0) continue;
    THypothesis h;
    double sw = 0, s[3] = {0, 0, 0}, ss[3][3] = {};
    const long comp = nComp++;
    const uint64_t k0 = keys[first];
    stack.assign(1, {uint32_t(first), {0, 0, 0}});
    cells[first].comp = comp;
    while (!stack.empty())
    {
      const auto [ci, off] = stack.back();
      stack.pop_back();
      const Cell& c = cells[ci];
      // the cell's sums about the component's reference: offsets off (its centre) + d
      const double m1[3] = {c.dx + c.w * off[0], c.dy + c.w * off[1], c.dt + c.w * off[2]};
      const double d[3] = {c.dx, c.dy, c.dt};
      const double dd[3][3] = {{c.dxx, c.dxy, c.dxt}, {c.dxy, c.dyy, c.dyt}, {c.dxt, c.dyt, c.dtt}};
      sw += c.w;
      h.particles += c.n * stride;
      for (int a = 0; a < 3; ++a)
      {
        s[a] += m1[a];
        for (int b = 0; b < 3; ++b)
          ss[a][b] += dd[a][b] + off[a] * d[b] + off[b] * d[a] + c.w * off[a] * off[b];
      }
      const uint64_t k = keys[ci];
      const long it = long(k % nt), ix = long((k / nt) % nx), iy = long(k / nt / nx);
      for (int ax = -1; ax <= 1; ++ax)
        for (int ay = -1; ay <= 1; ++ay)
          for (int at = -1; at <= 1; ++at)
          {
            if (!ax && !ay && !at) continue;
            const long jx = ix + ax, jy = iy + ay, jt = ((it + at) % nyaw + nyaw) % nyaw;
            if (jx < 0 || jy < 0 || jx >= long(nx) || jy >= long(ny)) continue;
            const uint32_t j = occ.find((uint64_t(jy) * nx + uint64_t(jx)) * nt + uint64_t(jt));
            if (j == detail::OccupiedCells::kAbsent || cells[j].comp >= 0) continue;
            cells[j].comp = comp;
            stack.push_back({j, {off[0] + ax * cxy, off[1] + ay * cxy, off[2] + at * cyaw}});
          }
    }
    if (sw <= 0 || sw / total < o.min_weight) continue;
    const double m[3] = {s[0] / sw, s[1] / sw, s[2] / sw};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) h.cov(a, b) = ss[a][b] / sw - m[a] * m[b];
    h.weight = sw / total;
    const uint64_t t0 = k0 % nt, x0i = (k0 / nt) % nx, y0i = k0 / nt / nx;
    h.x = x0 + (double(x0i) + 0.5) * cxy + m[0];
    h.y = y0 + (double(y0i) + 0.5) * cxy + m[1];
    h.yaw = mrpt::math::wrapToPi(-M_PI + (double(t0) + 0.5) * cyaw + m[2]);
    out.push_back(h);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const THypothesis& a, const THypothesis& b) { return a.weight > b.weight; });
  return out;
}

}  // namespace hmcl::pf
