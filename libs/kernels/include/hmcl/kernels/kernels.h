// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The filter's vectorized inner loops, over particles stored as structures of arrays.
//
// This library is compiled on its own, with the build machine's instruction set
// (-march=native unless HMCL_NATIVE_KERNELS=OFF) and hidden symbols, so Eigen's packet math
// (AVX2 / AVX-512 log, exp, sin, cos) runs here without the rest of the project, or MRPT's
// libraries, being built for that CPU. Only the plain-pointer functions below are exported.
// Every function is deterministic: the same inputs give the same outputs bit for bit on a
// given build, whatever thread calls it.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#if defined(__GNUC__)
#define HMCL_KERNEL_API __attribute__((visibility("default")))
#else
#define HMCL_KERNEL_API
#endif

namespace hmcl::kernels
{
/** Arrays the kernels read and write must start on a 64-byte boundary (and chunks at
 *  multiples of 8 elements): vectorized code peels a scalar prologue off unaligned data,
 *  whose transcendental functions round differently from the packet ones, so results would
 *  depend on where a buffer happened to be allocated (and so on the thread count). */
constexpr std::size_t kAlign = 64;
template <class T>
struct AlignedAllocator
{
  using value_type = T;
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U>&)
  {
  }
  T* allocate(std::size_t n)
  {
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(kAlign)));
  }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t(kAlign)); }
  template <class U>
  bool operator==(const AlignedAllocator<U>&) const
  {
    return true;
  }
  template <class U>
  bool operator!=(const AlignedAllocator<U>&) const
  {
    return false;
  }
};
template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

/** The instruction set the kernels were built for ("native: ...", "baseline"). */
HMCL_KERNEL_API const char* isa();

/** n poses: position and unit quaternion (w, x, y, z), each field its own array. */
struct TPoseSoA
{
  double *x, *y, *z, *qw, *qx, *qy, *qz;
};

/** Read-only poses, as the maps' batch likelihoods take them: position and unit quaternion
 *  (w, x, y, z), each field its own array. */
struct TPoseBatch
{
  std::size_t n = 0;
  const double* x = nullptr;
  const double* y = nullptr;
  const double* z = nullptr;
  const double *qw = nullptr, *qx = nullptr, *qy = nullptr, *qz = nullptr;
};

/** Prediction x_k = x_{k-1} (+) delta (+) Exp(eps), eps = L z (tangent order x y z rx ry
 *  rz; translation noise in the frame after delta, rotation noise on the right), composed as
 *  t' = t + R (td + Rd eps_t). */
struct TPredictParams
{
  double Rd[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< delta rotation, row-major
  double td[3] = {0, 0, 0};                    ///< delta translation
  int ndims = 0;                               ///< noise dimensions drawn (0: none)
  int dims[6] = {};                            ///< their tangent indices
  double L[6][6] = {};                         ///< lower Cholesky factor over dims
};
/** splitmix64's finalizer: a well-mixed 64-bit word from any (seed, index) combination
 *  (the filter's stream seeds, drawNormals' lanes). */
inline uint64_t mix64(uint64_t z)
{
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/** n draws of N(0, 1) from one stream, `seed`, into out[0 .. n rounded up to even): the
 *  Box-Muller transform, in Eigen's vectorized log / sqrt / sin / cos, of uniforms from 16
 *  interleaved instances of OpenCV's generator (cv::RNG::next, multiply-with-carry, each
 *  seeded from `seed` and its lane), so that both loops vectorize; OpenCV's own normals are
 *  scalar (about a quarter of a filter step: doc/benchmarks.md). u = (k + 1/2) 2^-23 for
 *  the top 23 bits k of a draw, so r = sqrt(-2 ln u1) <= 5.77: the draws are truncated
 *  beyond 5.77 sigma, a mass of 8e-9. Pair i is (r cos 2 pi u2, r sin 2 pi u2) at out[i],
 *  out[h + i], h = n/2 rounded up. The same seed and n give the same draws. */
HMCL_KERNEL_API void drawNormals(uint64_t seed, std::size_t n, float* out);

/** `normals[d * n + i]` is draw d of particle i (N(0, 1), d < ndims). */
HMCL_KERNEL_API void predict(const TPredictParams& p, const float* normals, std::size_t n,
                             const TPoseSoA& pose);

/** Side of a map tile [cells]: the tiled grid layout stores square tiles of kTile x kTile
 *  cells, only those a survey covers. */
constexpr int kTileShift = 4, kTile = 1 << kTileShift;
/** Heights of one tile: (kTile + 1)^2 values, the extra row and column repeating the first
 *  of the next tiles, so that a bilinear lookup reads one tile. */
constexpr int kTileStride = kTile + 1, kTileHeights = kTileStride * kTileStride;
/** A height value that marks an unknown cell. */
constexpr uint16_t kUnknownHeight = 0xffff;

/** The tiled layout of a grid: tile (tx, ty) covers cells [tx kTile, (tx + 1) kTile) x
 *  [ty kTile, ...); `slot[ty * ntx + tx]` is where its data lives, slot 0 being the empty
 *  tile (every cell unknown, no class) that stands for all unsurveyed ones. A cell's
 *  height is off[s] + scale * q (q < kUnknownHeight), scale a power of two and off a
 *  multiple of it, so that the value is exact in float whatever the arithmetic's order. */
struct TTiles
{
  const int32_t* slot = nullptr;
  /** Per tile, as slot[]: its slot in the low 32 bits, the bits of off[slot] in the high
   *  ones (one load where the heights need both). */
  const uint64_t* rec = nullptr;
  long ntx = 0;
  const uint16_t* q = nullptr;  ///< slot s, cell (lx, ly): q[s kTileHeights + ly kTileStride + lx]
  const float* off = nullptr;
  float scale = 1;
  /** Class maps: the class-palette entry of slot s, cell (lx, ly) is
   *  entries[base[s] + local[s kTile^2 + ly kTile + lx]] (see TClassParams); entry 0 is
   *  "no class". `local` has 3 bytes of padding after its last cell. */
  const uint8_t* local = nullptr;
  const uint32_t* base = nullptr;
  const uint32_t* entries = nullptr;
};

/** A 2.5D grid of heights at cell centres (x_min + ix res, y_min + iy res), row-major in iy,
 *  in `z`, or tiled (`tiles` set, `z` unused). */
struct TGrid
{
  const float* z = nullptr;
  long nx = 0, ny = 0;
  double xMin = 0, yMin = 0, res = 1;
  const TTiles* tiles = nullptr;
};

/** The feet one observation selects, in the base frame. */
struct TFeet
{
  int n = 0;
  double p[4][3] = {};
};

/** Rao-Blackwellized vertical update (doc/filter.md): each particle's Gaussian over
 *  (z, rotation about world x, about world y) gets Q added, then one scalar Kalman step per
 *  foot whose predictive density is at least rho; the pose takes the posterior mean shift
 *  and logw gains pw times the marginal log-likelihood (rejected feet count log rho, feet off
 *  the grid log outside). P[6] = P00 P01 P02 P11 P12 P22. */
struct TVerticalParams
{
  TGrid grid;
  TFeet feet;
  double sigma2 = 1e-4;  ///< foot height variance [m^2]
  double rho = 0.4432, logRho = 0, logOutside = 0;
  double Q[3] = {0, 0, 0};
  double pw = 1;
};
HMCL_KERNEL_API void verticalUpdate(const TVerticalParams& p, std::size_t n, const TPoseSoA& pose,
                                    float* const P[6], double* logw);
/** The prediction part alone (a step without foot contacts): P += diag(Q). */
HMCL_KERNEL_API void addVerticalNoise(const double Q[3], std::size_t n, float* const P[6]);

/** out[i] += sum over feet of log max(rho, N(d_z - M(d_x, d_y); 0, sigma)), or
 *  log outsideLik off the grid (paper eqs. 2-3). */
struct TElevationParams
{
  TGrid grid;
  TFeet feet;
  double sigma = 0.01, rho = 0.4432, outsideLik = 0.4432;
};
HMCL_KERNEL_API void elevationLogLikelihood(const TElevationParams& p, const TPoseBatch& poses,
                                            double* out);

/** Terrain-class likelihood (paper eqs. 6-8) from a per-cell table lik[cell * K + c] of the
 *  class-distance likelihood: per foot, l = sum_c w[c] lik[cell, c] + w0 (soft, or one class
 *  with weight 1 for argmax), l = max(rho_c, l), or outsideLik off the grid or on an
 *  unclassified cell (cls[cell] == 255). The nearest cell is used (lround).
 *
 *  log l of a cell is computed once per foot estimate: `memo` (one 64-bit word per cell,
 *  read and written atomically, so threads may share it) holds (epoch << 32 | float bits
 *  of log l); an entry whose epoch is not the foot's `epoch[f]` (never 0) is recomputed.
 *  The value is the same whoever computes it, so results do not depend on the threads. */
struct TClassParams
{
  /** Tiled class maps: the grid's tiles, whose cells name an entry of the palette of class
   *  neighbourhoods; lik, cls and memo are then per palette entry instead of per cell. */
  const TTiles* tiles = nullptr;
  /** Or a dense window of a tiled map: per cell of the nx x ny grid at (xMin, yMin), its
   *  palette entry. */
  const uint32_t* window = nullptr;
  const float* lik = nullptr;
  const uint8_t* cls = nullptr;  ///< per cell: class index, 255 unclassified
  /** The step's memo of log l per cell and foot estimate (epoch << 32 | float bits, 0 for
   *  none), owned by the caller's batch and zeroed by it: per palette entry for tiled maps;
   *  for a dense map per cell of the memoNx x memoNy cells from (memoX0, memoY0), the
   *  cells the feet can reach (outside it, log l is computed without the memo). */
  uint64_t* memo = nullptr;
  long memoX0 = 0, memoY0 = 0, memoNx = 0, memoNy = 0;
  int K = 0;
  long nx = 0, ny = 0;
  double xMin = 0, yMin = 0, res = 1;
  int nfeet = 0;
  double p[4][3] = {};               ///< feet in the base frame
  const double* w[4] = {};           ///< per foot: K class weights
  double w0[4] = {};                 ///< per foot: constant term
  uint32_t epoch[4] = {1, 2, 3, 4};  ///< per foot: its memo entries' tag (> 0, distinct)
  double rho = 0.08864, outsideLik = 0.08864;
};
HMCL_KERNEL_API void classLogLikelihood(const TClassParams& p, const TPoseBatch& poses,
                                        double* out);

/** The smallest and largest of v[0..n), n > 0 (a vectorized reduction). */
HMCL_KERNEL_API void range(std::size_t n, const double* v, double& mn, double& mx);

/** logw[i] -= max over logw (n > 0); returns that max, and the min before the shift in
 *  *min. */
HMCL_KERNEL_API double normalizeLogWeights(std::size_t n, double* logw, double* min);

/** The poses of n particles as 32-byte records {x, y, z, qw, qx, qy, qz as float, lin[i]}
 *  into `out` (64-byte aligned), with streaming stores: the trajectory ring is written once
 *  a step and read rarely, so it bypasses the cache. Then lin[i] = first + i. */
HMCL_KERNEL_API void packPoses(std::size_t n, const TPoseSoA& s, uint32_t* lin, uint32_t first,
                               void* out);

/** w[i] = exp(logw[i] - maxLogW), vectorized. */
HMCL_KERNEL_API void expWeights(std::size_t n, const double* logw, double maxLogW, double* w);

/** KLD-sampling's bins: x0 + [0, nx) * cxy, y0 + [0, ny) * cxy, z0 + [0, nz) * cyaw. */
struct TBinGrid
{
  double x0 = 0, y0 = 0, z0 = -M_PI, cxy = 1, cyaw = 1;
  uint64_t nx = 1, ny = 1, nz = 1;
};
/** Per pose: its bin (iz * ny + iy) * nx + ix in key (a whole number, as a double), the
 *  indices clamped to the grid; the yaw from the quaternion within 2e-8 rad (as
 *  modeCells). The grid must have fewer than 2^52 cells. */
HMCL_KERNEL_API void binKeys(const TBinGrid& g, std::size_t n, const TPoseSoA& pose, double* key);

/** The cells of the modes' search: x0 + [0, nx) * cxy, y0 + [0, ny) * cxy, and nt sectors of
 *  yaw from -pi. */
struct TModeGrid
{
  double x0 = 0, y0 = 0, cxy = 0.25;
  uint64_t nx = 1, ny = 1, nt = 12;
};
/** Per particle: w = exp(logw - maxLogW); with w > wMin its cell (iy * nx + ix) * nt + it
 *  in key (an integer, as a double; indices clamped to the grid) and its offsets from the cell's
 * centre (dx, dy [m], dt [rad]; the yaw from the quaternion within 2e-8 rad), else key = -1. */
HMCL_KERNEL_API void modeCells(const TModeGrid& g, std::size_t n, const double* logw,
                               double maxLogW, double wMin, const TPoseSoA& pose, double* w,
                               double* key, double* dx, double* dy, double* dt);

/** Weighted sums of one chunk, relative to its largest log-weight `maxLogW`: with
 *  w_i = exp(logw_i - maxLogW): sw = sum w, sw2 = sum w^2, and sum w * (x - ref, y - ref,
 *  z - ref, their squares, R[0..8], cos yaw, sin yaw). The filter combines chunks exactly
 *  (log-sum-exp) into the step's weighted mean, spread and ESS. */
struct TMoments
{
  double maxLogW = 0;
  double minLogW = HUGE_VAL;  ///< the smallest log-weight (merged: of all chunks)
  std::size_t best = 0;       ///< index of the (first) largest log-weight in the chunk (not merged)
  double sw = 0, sw2 = 0;
  double sx = 0, sy = 0, sz = 0, sxx = 0, syy = 0, szz = 0;
  double sR[9] = {};
  double scos = 0, ssin = 0;
  /** Adds `o`, rescaling whichever has the smaller maxLogW. */
  HMCL_KERNEL_API void merge(const TMoments& o);

 private:
  void mergeSums(const TMoments& o);  ///< merge() without minLogW
};
/** `w`: n doubles of scratch. */
HMCL_KERNEL_API TMoments moments(std::size_t n, const double* logw, const TPoseSoA& pose,
                                 const double ref[3], double* w);

}  // namespace hmcl::kernels
