// SPDX-License-Identifier: BSD-3-Clause
// Each kernel works in stages over a chunk of particles: plain loops over arrays, which the
// compiler vectorizes, and Eigen array expressions for the transcendental functions (Eigen's
// packet log / exp / sin / cos). Rotation angles of noise and corrections (at most a few
// degrees) go through single-precision sin / cos, relative error ~1e-7 of the angle; every
// quaternion is renormalized in double precision after each product.
#include <hmcl/kernels/kernels.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <vector>
#if defined(__x86_64__) || defined(__SSE2__)
#include <immintrin.h>
#endif

namespace hmcl::kernels
{
namespace
{
using ArrD = Eigen::Map<Eigen::ArrayXd>;
using ArrF = Eigen::Map<Eigen::ArrayXf>;

/** Per-thread scratch, grown on demand (no allocation once warm). */
struct Scratch
{
  AlignedVector<double> d;
  AlignedVector<float> f;
  double* doubles(std::size_t n)
  {
    if (d.size() < n) d.resize(n);
    return d.data();
  }
  float* floats(std::size_t n)
  {
    if (f.size() < n) f.resize(n);
    return f.data();
  }
};
Scratch& scratch()
{
  thread_local Scratch s;
  return s;
}

/** A rotation matrix, row-major; T is double or float (the vertical update's lanes). */
template <class T>
struct RotT
{
  T m[9];
};
using Rot = RotT<double>;
template <class T>
inline RotT<T> toMatrix(T w, T x, T y, T z)
{
  const T xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z, wx = w * x,
          wy = w * y, wz = w * z;
  return RotT<T>{{1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy), 2 * (xy + wz), 1 - 2 * (xx + zz),
                  2 * (yz - wx), 2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)}};
}
/** a (x) b. */
inline void qmul(double aw, double ax, double ay, double az, double bw, double bx, double by,
                 double bz, double& w, double& x, double& y, double& z)
{
  w = aw * bw - ax * bx - ay * by - az * bz;
  x = aw * bx + ax * bw + ay * bz - az * by;
  y = aw * by - ax * bz + ay * bw + az * bx;
  z = aw * bz + ax * by - ay * bx + az * bw;
}
/** a (x) b, then normalized. */
inline void qmulNormalized(double aw, double ax, double ay, double az, double bw, double bx,
                           double by, double bz, double& w, double& x, double& y, double& z)
{
  qmul(aw, ax, ay, az, bw, bx, by, bz, w, x, y, z);
  const double s = 1.0 / std::sqrt(w * w + x * x + y * y + z * z);
  w *= s, x *= s, y *= s, z *= s;
}

/** The float in bits [shift, shift + 32) of v. */
inline float floatBits(uint64_t v, int shift)
{
  const uint32_t u = uint32_t(v >> shift);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

/** Bilinear height at grid coordinates (u, v), in cells from the first cell centre; `in` =
 *  1 inside the grid, else 0 (heights at cell centres). Written with clamps instead of
 *  branches, and 32-bit cell indices, so that the loops calling it vectorize (gathers); T is
 *  double or float (the vertical update's single-precision lanes). */
template <class T>
inline T bilinearCells(const TGrid& g, T u, T v, T& in)
{
  const T nx1 = T(g.nx - 1), ny1 = T(g.ny - 1);
  in = (u >= 0 && v >= 0 && u <= nx1 && v <= ny1) ? T(1) : T(0);
  const T cx = std::min(std::max(u, T(0)), nx1), cy = std::min(std::max(v, T(0)), ny1);
  const int ix = int(std::min(cx, nx1 - 1)), iy = int(std::min(cy, ny1 - 1));
  const T ax = cx - T(ix), ay = cy - T(iy);
  const int nx = int(g.nx), k = iy * nx + ix;
  // each row's two neighbours in one 64-bit load: half as many gathered elements
  uint64_t r0, r1;
  std::memcpy(&r0, g.z + k, 8);
  std::memcpy(&r1, g.z + k + nx, 8);
  const T z00 = floatBits(r0, 0), z01 = floatBits(r0, 32), z10 = floatBits(r1, 0),
          z11 = floatBits(r1, 32);
  const T h = (1 - ay) * ((1 - ax) * z00 + ax * z01) + ay * ((1 - ax) * z10 + ax * z11);
  // an unknown cell (NaN) among the four weighs as outside the map
  const bool known = h == h;
  in = known ? in : T(0);
  return known ? h : T(0);
}
/** bilinearCells on a tiled grid: the same clamps and the same arithmetic on the same
 *  (exactly dequantized) heights, so both layouts give the same values. */
template <class T>
inline T bilinearTiled(const TGrid& g, T u, T v, T& in)
{
  const T nx1 = T(g.nx - 1), ny1 = T(g.ny - 1);
  in = (u >= 0 && v >= 0 && u <= nx1 && v <= ny1) ? T(1) : T(0);
  const T cx = std::min(std::max(u, T(0)), nx1), cy = std::min(std::max(v, T(0)), ny1);
  const int ix = int(std::min(cx, nx1 - 1)), iy = int(std::min(cy, ny1 - 1));
  const T ax = cx - T(ix), ay = cy - T(iy);
  const TTiles& t = *g.tiles;
  const uint64_t rec = t.rec[(iy >> kTileShift) * int(t.ntx) + (ix >> kTileShift)];
  const int s = int(uint32_t(rec));
  const int k = s * kTileHeights + (iy & (kTile - 1)) * kTileStride + (ix & (kTile - 1));
  int32_t r0, r1;  // each row's two neighbours in one load
  std::memcpy(&r0, t.q + k, 4);
  std::memcpy(&r1, t.q + k + kTileStride, 4);
  const float o = floatBits(rec, 32), sc = t.scale;
  // an unknown value (0xffff) becomes NaN, all bits of its float set, in integer
  // operations: a select on an integer condition would keep the loops from vectorizing
  const auto height = [&](int q)
  {
    const float z = o + sc * float(q);
    uint32_t b;
    std::memcpy(&b, &z, 4);
    b |= uint32_t(-((q + 1) >> 16));
    float r;
    std::memcpy(&r, &b, 4);
    return r;
  };
  const T z00 = height(r0 & 0xffff), z01 = height((r0 >> 16) & 0xffff), z10 = height(r1 & 0xffff),
          z11 = height((r1 >> 16) & 0xffff);
  const T h = (1 - ay) * ((1 - ax) * z00 + ax * z01) + ay * ((1 - ax) * z10 + ax * z11);
  // an unknown cell among the four weighs as outside the map
  const bool known = h == h;
  in = known ? in : T(0);
  return known ? h : T(0);
}
/** The grid's height at grid coordinates (u, v), of either layout. */
template <bool Tiled, class T>
inline T gridHeight(const TGrid& g, T u, T v, T& in)
{
  if constexpr (Tiled)
    return bilinearTiled(g, u, v, in);
  else
    return bilinearCells(g, u, v, in);
}
/** Bilinear height at world (gx, gy). */
template <bool Tiled>
inline double bilinear(const TGrid& g, double gx, double gy, double& in)
{
  const double inv = 1.0 / g.res;  // hoisted out of the loops by the compiler
  return gridHeight<Tiled>(g, (gx - g.xMin) * inv, (gy - g.yMin) * inv, in);
}
}  // namespace

const char* isa()
{
#if defined(__AVX512F__)
  return "AVX-512";
#elif defined(__AVX2__)
  return "AVX2";
#elif defined(__AVX__)
  return "AVX";
#elif defined(__SSE2__)
  return "SSE2";
#else
  return "scalar";
#endif
}

namespace
{
template <bool Noisy>
void composeAll(std::size_t n, const TPoseSoA& s, double dw, double dx, double dy, double dz,
                const double* Rd, double tdx, double tdy, double tdz, const double* eps,
                const float* hf, const float* sh, const float* ch)
{
  double *X = s.x, *Y = s.y, *Z = s.z, *QW = s.qw, *QX = s.qx, *QY = s.qy, *QZ = s.qz;
  const double d0 = Rd[0], d1 = Rd[1], d2 = Rd[2], d3 = Rd[3], d4 = Rd[4], d5 = Rd[5], d6 = Rd[6],
               d7 = Rd[7], d8 = Rd[8];
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i)
  {
    const Rot R = toMatrix(QW[i], QX[i], QY[i], QZ[i]);
    // t' = t + R (td + Rd eps): the translation noise is in the frame after delta
    double vx = tdx, vy = tdy, vz = tdz;
    if constexpr (Noisy)
    {
      const double ex = eps[i], ey = eps[n + i], ez = eps[2 * n + i];
      vx += d0 * ex + d1 * ey + d2 * ez;
      vy += d3 * ex + d4 * ey + d5 * ez;
      vz += d6 * ex + d7 * ey + d8 * ez;
    }
    const double tx = X[i] + R.m[0] * vx + R.m[1] * vy + R.m[2] * vz;
    const double ty = Y[i] + R.m[3] * vx + R.m[4] * vy + R.m[5] * vz;
    const double tz = Z[i] + R.m[6] * vx + R.m[7] * vy + R.m[8] * vz;
    double w, x, y, z;
    if constexpr (Noisy)
    {
      // both products of unit quaternions; one normalization after the second
      qmul(QW[i], QX[i], QY[i], QZ[i], dw, dx, dy, dz, w, x, y, z);
      // Exp(w) = (cos(|w|/2), sin(|w|/2) w / |w|)
      const double th = 2.0 * double(hf[i]);
      const double k = double(sh[i]) / std::max(th, 1e-300);  // sin(th/2)/th, 0 at th = 0
      qmulNormalized(w, x, y, z, double(ch[i]), k * eps[3 * n + i], k * eps[4 * n + i],
                     k * eps[5 * n + i], w, x, y, z);
    }
    else
      qmulNormalized(QW[i], QX[i], QY[i], QZ[i], dw, dx, dy, dz, w, x, y, z);
    X[i] = tx, Y[i] = ty, Z[i] = tz;
    QW[i] = w, QX[i] = x, QY[i] = y, QZ[i] = z;
  }
}

/** predict() on n <= kBlock particles; draw d of particle i at normals[d * stride + i]. */
void predictBlock(const TPredictParams& p, double dw, double dx, double dy, double dz,
                  const float* normals, std::size_t stride, std::size_t n, const TPoseSoA& s)
{
  const double tdx = p.td[0], tdy = p.td[1], tdz = p.td[2];
  double* eps = scratch().doubles(6 * n);
  float* hf = scratch().floats(3 * n);
  float *sh = hf + n, *ch = hf + 2 * n;
  if (p.ndims > 0)
  {
    // eps = L z, tangent order x y z rx ry rz
    for (int k = 0; k < 6; ++k)
    {
      double* e = eps + std::size_t(k) * n;
      std::fill(e, e + n, 0.0);
    }
    for (int a = 0; a < p.ndims; ++a)
      for (int b = 0; b <= a; ++b)
      {
        const double l = p.L[a][b];
        if (l == 0) continue;
        double* e = eps + std::size_t(p.dims[a]) * n;
        const float* z = normals + std::size_t(b) * stride;
#pragma omp simd
        for (std::size_t i = 0; i < n; ++i) e[i] += l * double(z[i]);
      }
    const double *wx = eps + 3 * n, *wy = eps + 4 * n, *wz = eps + 5 * n;
#pragma omp simd
    for (std::size_t i = 0; i < n; ++i)
      hf[i] = float(0.5 * std::sqrt(wx[i] * wx[i] + wy[i] * wy[i] + wz[i] * wz[i]));
    ArrF(sh, Eigen::Index(n)) = ArrF(hf, Eigen::Index(n)).sin();
    ArrF(ch, Eigen::Index(n)) = ArrF(hf, Eigen::Index(n)).cos();
    composeAll<true>(n, s, dw, dx, dy, dz, p.Rd, tdx, tdy, tdz, eps, hf, sh, ch);
  }
  else
    composeAll<false>(n, s, dw, dx, dy, dz, p.Rd, tdx, tdy, tdz, eps, hf, sh, ch);
}
}  // namespace

void predict(const TPredictParams& p, const float* normals, std::size_t n, const TPoseSoA& s)
{
  const Eigen::Matrix3d Rd = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.Rd);
  const Eigen::Quaterniond qd(Rd);
  // in blocks whose scratch stays in L1 (per particle: blocking changes no result)
  constexpr std::size_t kBlock = 128;
  for (std::size_t o = 0; o < n; o += kBlock)
    predictBlock(p, qd.w(), qd.x(), qd.y(), qd.z(), normals + o, n, std::min(kBlock, n - o),
                 TPoseSoA{s.x + o, s.y + o, s.z + o, s.qw + o, s.qx + o, s.qy + o, s.qz + o});
}

void drawNormals(uint64_t seed, std::size_t n, float* out)
{
  constexpr int kLanes = 16;
  cv::RNG g[kLanes];
  for (int l = 0; l < kLanes; ++l)
    g[l] = cv::RNG(mix64(seed + uint64_t(l) * 0x9E3779B97F4A7C15ull));
  const std::size_t h = (n + 1) / 2;
  constexpr std::size_t kBlock = 256;  // a multiple of kLanes
  constexpr float kScale = 1.0f / float(1 << 23);
  alignas(64) float r[kBlock], t[kBlock], c[kBlock];
  const auto uniforms = [&](float* u, float scale)
  {
    for (std::size_t i = 0; i < kBlock; i += kLanes)
#pragma omp simd
      for (int l = 0; l < kLanes; ++l)
        u[i + std::size_t(l)] =
            (float(g[l].next() >> 9) + 0.5f) * scale;  // k + 1/2: 24 bits, exact
  };
  for (std::size_t o = 0; o < h; o += kBlock)
  {
    const std::size_t m = std::min(kBlock, h - o);
    uniforms(r, kScale);
    uniforms(t, float(2 * M_PI) * kScale);
    // whole aligned blocks: every draw through the same packet code, whatever `out`'s
    // alignment (Eigen would do unaligned heads and tails with scalar sin / cos)
    using Block = Eigen::Map<Eigen::Array<float, kBlock, 1>, Eigen::Aligned64>;
    Block R(r), T(t), C(c);
    R = (-2.0f * R.log()).sqrt();
    C = R * T.cos();
    T = R * T.sin();
    std::copy(c, c + m, out + o);
    std::copy(t, t + m, out + h + o);
  }
}

void addVerticalNoise(const double Q[3], std::size_t n, float* const P[6])
{
  float *P00 = P[0], *P11 = P[3], *P22 = P[5];
  const float q0 = float(Q[0]), q1 = float(Q[1]), q2 = float(Q[2]);
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i)
  {
    P00[i] += q0;
    P11[i] += q1;
    P22[i] += q2;
  }
}

namespace
{
/** The vertical update of n <= kBlock particles. The per-foot work (residuals, gating, the
 *  sequential Kalman steps) runs in single precision, twice the lanes of double: positions
 *  enter as grid coordinates computed in double, heights and covariances are well inside
 *  float's range and precision (cm, mrad). P is stored in float and updated in place; the
 *  pose and logw stay double. */
template <int NF, bool Tiled>
void verticalUpdateN(const TVerticalParams& p, std::size_t n, const TPoseSoA& s, float* const P[6],
                     double* logw)
{
  // per foot f: r, J1, J2, inside, 1 / s2, -m2 (prior); then per particle: d (3), sin and
  // cos of the two half angles (4). P is updated in place (P + Q in stage 1).
  float* buf = scratch().floats(std::size_t(6 * NF + 7) * n);
  const auto col = [&](int k) { return buf + std::size_t(k) * n; };
  float *ddz = col(6 * NF), *dda = col(6 * NF + 1), *ddb = col(6 * NF + 2);
  const float sigma2 = float(p.sigma2);
  const double inv = 1.0 / p.grid.res;
  const float invf = float(inv);
  const float Q0 = float(p.Q[0]), Q1 = float(p.Q[1]), Q2 = float(p.Q[2]);
  // stage 1: residuals and Jacobians of all feet (one rotation matrix per particle), and
  // their gating statistics under the prior
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i)
  {
    const RotT<float> R = toMatrix(float(s.qw[i]), float(s.qx[i]), float(s.qy[i]), float(s.qz[i]));
    const float u0 = float((s.x[i] - p.grid.xMin) * inv), v0 = float((s.y[i] - p.grid.yMin) * inv);
    const float z = float(s.z[i]);
    const float p00 = P[0][i] + Q0, p01 = P[1][i], p02 = P[2][i];
    const float p11 = P[3][i] + Q1, p12 = P[4][i], p22 = P[5][i] + Q2;
    P[0][i] = p00, P[1][i] = p01, P[2][i] = p02, P[3][i] = p11, P[4][i] = p12, P[5][i] = p22;
#pragma GCC unroll 4
    for (int f = 0; f < NF; ++f)
    {
      const float fx = float(p.feet.p[f][0]), fy = float(p.feet.p[f][1]),
                  fz = float(p.feet.p[f][2]);
      const float ox = R.m[0] * fx + R.m[1] * fy + R.m[2] * fz;
      const float oy = R.m[3] * fx + R.m[4] * fy + R.m[5] * fz;
      const float gz = R.m[6] * fx + R.m[7] * fy + R.m[8] * fz + z;
      float inside;
      const float ri = gz - gridHeight<Tiled>(p.grid, u0 + ox * invf, v0 + oy * invf, inside);
      // a = (1, J1, J2) = (1, oy, -ox): s2 = a' P a + sigma^2
      const float pa0 = p00 + p01 * oy - p02 * ox;
      const float pa1 = p01 + p11 * oy - p12 * ox;
      const float pa2 = p02 + p12 * oy - p22 * ox;
      const float iv = 1.0f / (pa0 + oy * pa1 - ox * pa2 + sigma2);
      float* c = buf + std::size_t(6 * f) * n + i;
      c[0] = ri;
      c[n] = oy;
      c[2 * n] = -ox;
      c[3 * n] = inside;
      c[4 * n] = iv;
      c[5 * n] = -ri * ri * iv;
    }
  }
  // the prior predictive density N(r; 0, s2) >= rho  <=>  exp(-m2) / s2 >= 2 pi rho^2;
  // exp(-m2) in -m2's place
  for (int f = 0; f < NF; ++f)
  {
    ArrF M(col(6 * f + 5), Eigen::Index(n));
    M = M.exp();
  }
  const float gate = float(2 * M_PI * p.rho * p.rho);
  // stage 2: sequential scalar Kalman updates over the accepted feet, all in float (no
  // double in the loop, so that it vectorizes): the normalizers as prod_f s2_f / sigma^2
  // (>= 1, no underflow) and the count of accepted feet
  const float logRho = float(p.logRho), logOut = float(p.logOutside);
  const float invSigma2 = 1.0f / sigma2, log2piSigma2 = float(std::log(2 * M_PI * p.sigma2));
  float *lvf = col(6 * NF + 3), *prf = col(6 * NF + 4);
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i)
  {
    float p00 = P[0][i], p01 = P[1][i], p02 = P[2][i], p11 = P[3][i], p12 = P[4][i], p22 = P[5][i];
    float d0 = 0, d1 = 0, d2 = 0, q = 0, pr = 1, base = 0, nacc = 0;
#pragma GCC unroll 4
    for (int f = 0; f < NF; ++f)
    {
      const float* c = buf + std::size_t(6 * f) * n + i;
      const float a1 = c[n], a2 = c[2 * n];
      const bool inside = c[3 * n] != 0;
      const bool acc = inside & (c[5 * n] * c[4 * n] >= gate);
      base += inside ? (acc ? 0.0f : logRho) : logOut;
      const float pa0 = p00 + p01 * a1 + p02 * a2;
      const float pa1 = p01 + p11 * a1 + p12 * a2;
      const float pa2 = p02 + p12 * a1 + p22 * a2;
      const float s2 = pa0 + a1 * pa1 + a2 * pa2 + sigma2;
      const float ri = c[0] + d0 + a1 * d1 + a2 * d2;
      const float g = acc ? 1.0f / s2 : 0.0f;
      q += ri * ri * g;
      pr *= acc ? s2 * invSigma2 : 1.0f;
      nacc += acc ? 1.0f : 0.0f;
      d0 -= pa0 * g * ri, d1 -= pa1 * g * ri, d2 -= pa2 * g * ri;
      p00 -= pa0 * pa0 * g, p01 -= pa0 * pa1 * g, p02 -= pa0 * pa2 * g;
      p11 -= pa1 * pa1 * g, p12 -= pa1 * pa2 * g, p22 -= pa2 * pa2 * g;
    }
    P[0][i] = p00, P[1][i] = p01, P[2][i] = p02, P[3][i] = p11, P[4][i] = p12, P[5][i] = p22;
    lvf[i] = base - 0.5f * (q + nacc * log2piSigma2);
    prf[i] = pr;
    ddz[i] = d0, dda[i] = 0.5f * d1, ddb[i] = 0.5f * d2;
  }
  ArrF(prf, Eigen::Index(n)) = ArrF(prf, Eigen::Index(n)).log();
  const double pw = p.pw;
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) logw[i] += pw * (double(lvf[i]) - 0.5 * double(prf[i]));
  // stage 3: the mean shift, x' = (Rx(da) Ry(db)) x with z += dz (through the base origin);
  // half angles in dda, ddb
  float *sa = col(6 * NF + 3), *ca = col(6 * NF + 4), *sb = col(6 * NF + 5),
        *cb = col(6 * NF + 6);  // lvf and prf are used up
  ArrF(sa, Eigen::Index(n)) = ArrF(dda, Eigen::Index(n)).sin();
  ArrF(ca, Eigen::Index(n)) = ArrF(dda, Eigen::Index(n)).cos();
  ArrF(sb, Eigen::Index(n)) = ArrF(ddb, Eigen::Index(n)).sin();
  ArrF(cb, Eigen::Index(n)) = ArrF(ddb, Eigen::Index(n)).cos();
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i)
  {
    const double A = sa[i], B = ca[i], C = sb[i], D = cb[i];
    double w, x, y, z;
    qmulNormalized(B * D, A * D, B * C, A * C, s.qw[i], s.qx[i], s.qy[i], s.qz[i], w, x, y, z);
    s.qw[i] = w, s.qx[i] = x, s.qy[i] = y, s.qz[i] = z;
    s.z[i] += double(ddz[i]);
  }
}
}  // namespace

void verticalUpdate(const TVerticalParams& p, std::size_t n, const TPoseSoA& s, float* const P[6],
                    double* logw)
{
  // In blocks of kBlock particles, so that the per-foot scratch columns (31 floats a
  // particle with 4 feet: 32 KB) stay in L1, and each stage's loop still runs 16 vector
  // iterations (blocks of 64 gave 4, and a slower step). Every stage is per particle:
  // blocking changes no result.
  constexpr std::size_t kBlock = 256;
  using Fn = void (*)(const TVerticalParams&, std::size_t, const TPoseSoA&, float* const*, double*);
  static constexpr Fn kByFeet[2][5] = {
      {verticalUpdateN<0, false>, verticalUpdateN<1, false>, verticalUpdateN<2, false>,
       verticalUpdateN<3, false>, verticalUpdateN<4, false>},
      {verticalUpdateN<0, true>, verticalUpdateN<1, true>, verticalUpdateN<2, true>,
       verticalUpdateN<3, true>, verticalUpdateN<4, true>}};
  const Fn fn = kByFeet[p.grid.tiles ? 1 : 0][std::clamp(p.feet.n, 0, 4)];
  for (std::size_t o = 0; o < n; o += kBlock)
  {
    const std::size_t m = std::min(kBlock, n - o);
    const TPoseSoA so{s.x + o, s.y + o, s.z + o, s.qw + o, s.qx + o, s.qy + o, s.qz + o};
    float* const Po[6] = {P[0] + o, P[1] + o, P[2] + o, P[3] + o, P[4] + o, P[5] + o};
    fn(p, m, so, Po, logw + o);
  }
}

namespace
{
template <bool Tiled>
void elevationLogLikelihoodT(const TElevationParams& p, const TPoseBatch& b, double* out)
{
  const std::size_t n = b.n;
  const int nf = p.feet.n;
  if (nf == 0 || n == 0) return;
  double* buf = scratch().doubles(std::size_t(2 * nf) * n);
  const double inv2s2 = 0.5 / (p.sigma * p.sigma);
  const double c = 1.0 / (std::sqrt(2 * M_PI) * p.sigma);
  // foot by foot, each particle's rotation rebuilt per foot: with the foot loop inside,
  // its run-time trip count costs more than the rebuild (pf_step/HLG/ours_sampled)
  for (int f = 0; f < nf; ++f)
  {
    const double fx = p.feet.p[f][0], fy = p.feet.p[f][1], fz = p.feet.p[f][2];
    double *e = buf + std::size_t(2 * f) * n, *in = e + n;
#pragma omp simd
    for (std::size_t i = 0; i < n; ++i)
    {
      const Rot R = toMatrix(b.qw[i], b.qx[i], b.qy[i], b.qz[i]);
      const double gx = R.m[0] * fx + R.m[1] * fy + R.m[2] * fz + b.x[i];
      const double gy = R.m[3] * fx + R.m[4] * fy + R.m[5] * fz + b.y[i];
      const double gz = R.m[6] * fx + R.m[7] * fy + R.m[8] * fz + b.z[i];
      double inside;
      const double r = gz - bilinear<Tiled>(p.grid, gx, gy, inside);
      e[i] = -r * r * inv2s2;
      in[i] = inside;
    }
    ArrD E(e, Eigen::Index(n)), I(in, Eigen::Index(n));
    E = (I != 0).select((c * E.exp()).max(p.rho), p.outsideLik).log();
  }
  for (int f = 0; f < nf; ++f)
  {
    const double* e = buf + std::size_t(2 * f) * n;
#pragma omp simd
    for (std::size_t i = 0; i < n; ++i) out[i] += e[i];
  }
}

}  // namespace

void elevationLogLikelihood(const TElevationParams& p, const TPoseBatch& b, double* out)
{
  if (p.grid.tiles)
    elevationLogLikelihoodT<true>(p, b, out);
  else
    elevationLogLikelihoodT<false>(p, b, out);
}

void classLogLikelihood(const TClassParams& p, const TPoseBatch& b, double* out)
{
  const std::size_t n = b.n;
  const int nf = p.nfeet, K = p.K;
  if (nf == 0 || n == 0) return;
  double* l = scratch().doubles(n);
  int* cell = reinterpret_cast<int*>(scratch().floats(2 * n));
  int* const mcell = cell + n;  // the memo's entry (-1: none) where it is not the cell's
  const double floor = std::max(p.rho, 1e-300), inv = 1.0 / p.res;
  const double ux = double(p.nx) - 0.5, uy = double(p.ny) - 0.5;
  const int nx = int(p.nx), ny = int(p.ny);
  const double logOutside = std::log(std::max(floor, p.outsideLik));
  for (int f = 0; f < nf; ++f)
  {
    const double fx = p.p[f][0], fy = p.p[f][1], fz = p.p[f][2];
    const double* w = p.w[f];
    const double w0 = p.w0[f];
    const uint64_t tag = uint64_t(p.epoch[f]) << 32;
    // the nearest cell (lround(u) = int(u + 0.5) for u > -0.5); -1 off the grid
    const auto nearest = [&](std::size_t i, int& cx, int& cy)
    {
      const Rot R = toMatrix(b.qw[i], b.qx[i], b.qy[i], b.qz[i]);
      const double gx = R.m[0] * fx + R.m[1] * fy + R.m[2] * fz + b.x[i];
      const double gy = R.m[3] * fx + R.m[4] * fy + R.m[5] * fz + b.y[i];
      const double u = (gx - p.xMin) * inv, v = (gy - p.yMin) * inv;
      cx = int(std::min(std::max(u, 0.0), ux) + 0.5);
      cy = int(std::min(std::max(v, 0.0), uy) + 0.5);
      return (u > -0.5) & (v > -0.5) & (u < ux) & (v < uy);
    };
    if (p.tiles)
    {
      // a tiled map: the cell's palette entry, whose memo and table take the cell's place
      const TTiles& t = *p.tiles;
      const int ntx = int(t.ntx);
#pragma omp simd
      for (std::size_t i = 0; i < n; ++i)
      {
        int cx, cy;
        const bool in = nearest(i, cx, cy);
        // clamped onto the grid, so that every load is valid and unconditional (off the
        // grid the result is dropped); the byte of `local` read as the low byte of a 32-bit
        // load, which gathers (the array is padded)
        const int x = std::min(cx, nx - 1), y = std::min(cy, ny - 1);
        const int s = t.slot[(y >> kTileShift) * ntx + (x >> kTileShift)];
        uint32_t l4;
        std::memcpy(&l4,
                    t.local + s * kTile * kTile + (y & (kTile - 1)) * kTile + (x & (kTile - 1)), 4);
        const int e = int(t.entries[t.base[s] + (l4 & 0xffu)]);
        cell[i] = in ? e : -1;
      }
    }
    else if (p.window)
    {
#pragma omp simd
      for (std::size_t i = 0; i < n; ++i)
      {
        int cx, cy;
        const bool in = nearest(i, cx, cy);
        const int e = int(p.window[std::min(cy, ny - 1) * nx + std::min(cx, nx - 1)]);
        cell[i] = in ? e : -1;
      }
    }
    else
    {
      const int mx0 = int(p.memoX0), my0 = int(p.memoY0), mnx = int(p.memoNx), mny = int(p.memoNy);
#pragma omp simd
      for (std::size_t i = 0; i < n; ++i)
      {
        int cx, cy;
        const bool in = nearest(i, cx, cy);
        cell[i] = in ? cy * nx + cx : -1;
        const int mx = cx - mx0, my = cy - my0;
        mcell[i] = (mx >= 0) & (my >= 0) & (mx < mnx) & (my < mny) ? my * mnx + mx : -1;
      }
    }
    const bool dense = !p.tiles && !p.window;
    // log l per cell, from the memo or computed (once per cell and estimate)
    for (std::size_t i = 0; i < n; ++i)
    {
      const int k = cell[i];
      if (k < 0)
      {
        l[i] = logOutside;
        continue;
      }
      const int m = dense ? mcell[i] : k;
      uint64_t* const slot = m >= 0 ? p.memo + m : nullptr;
      if (slot)
      {
        const uint64_t e = __atomic_load_n(slot, __ATOMIC_RELAXED);
        if ((e & 0xffffffff00000000ull) == tag)
        {
          l[i] = double(floatBits(e, 0));
          continue;
        }
      }
      double v = p.outsideLik;
      if (p.cls[k] != 255)
      {
        const float* t = p.lik + long(k) * K;
        v = w0;
        for (int j = 0; j < K; ++j) v += w[j] * double(t[j]);
      }
      const float lv = float(std::log(std::max(floor, v)));
      uint32_t bits;
      std::memcpy(&bits, &lv, 4);
      if (slot) __atomic_store_n(slot, tag | bits, __ATOMIC_RELAXED);
      l[i] = double(lv);
    }
#pragma omp simd
    for (std::size_t i = 0; i < n; ++i) out[i] += l[i];
  }
}

namespace
{
/** The largest and smallest of logw[0..n), n > 0 (a vectorized reduction). */
void extrema(std::size_t n, const double* logw, double& mx, double& mn)
{
  mx = logw[0], mn = logw[0];
#pragma omp simd reduction(max : mx) reduction(min : mn)
  for (std::size_t i = 0; i < n; ++i) mx = std::max(mx, logw[i]), mn = std::min(mn, logw[i]);
}
}  // namespace

void range(std::size_t n, const double* v, double& mn, double& mx)
{
  extrema(n, v, mx, mn);
}

double normalizeLogWeights(std::size_t n, double* logw, double* min)
{
  double mx, mn;
  extrema(n, logw, mx, mn);
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) logw[i] -= mx;
  *min = mn;
  return mx;
}

namespace
{
#if defined(__AVX__)
/** 8 doubles to 8 floats. */
inline __m256 toFloat8(const double* p)
{
#if defined(__AVX512F__)
  return _mm512_cvtpd_ps(_mm512_loadu_pd(p));
#else
  return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm256_cvtpd_ps(_mm256_loadu_pd(p))),
                              _mm256_cvtpd_ps(_mm256_loadu_pd(p + 4)), 1);
#endif
}
/** r[k][j] <- r[j][k]: 8 fields of 8 particles to 8 records. */
inline void transpose8(__m256 r[8])
{
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 s0 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s1 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 s2 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s3 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 s4 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s5 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 s6 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s7 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(3, 2, 3, 2));
  r[0] = _mm256_permute2f128_ps(s0, s4, 0x20), r[4] = _mm256_permute2f128_ps(s0, s4, 0x31);
  r[1] = _mm256_permute2f128_ps(s1, s5, 0x20), r[5] = _mm256_permute2f128_ps(s1, s5, 0x31);
  r[2] = _mm256_permute2f128_ps(s2, s6, 0x20), r[6] = _mm256_permute2f128_ps(s2, s6, 0x31);
  r[3] = _mm256_permute2f128_ps(s3, s7, 0x20), r[7] = _mm256_permute2f128_ps(s3, s7, 0x31);
}
#endif
}  // namespace

void packPoses(std::size_t n, const TPoseSoA& s, uint32_t* lin, uint32_t first, void* out)
{
  const double *X = s.x, *Y = s.y, *Z = s.z, *QW = s.qw, *QX = s.qx, *QY = s.qy, *QZ = s.qz;
  auto* o = static_cast<float*>(out);
  std::size_t i0 = 0;
#if defined(__AVX__)
  // 8 particles at a time: their fields converted and transposed in registers into 8
  // records, streamed out in whole cache lines (`out` is 64-byte aligned; records stored
  // one field at a time, then reloaded whole, stall on store forwarding)
  for (; i0 + 8 <= n; i0 += 8)
  {
    __m256 r[8] = {
        toFloat8(X + i0),
        toFloat8(Y + i0),
        toFloat8(Z + i0),
        toFloat8(QW + i0),
        toFloat8(QX + i0),
        toFloat8(QY + i0),
        toFloat8(QZ + i0),
        _mm256_castsi256_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(lin + i0)))};
    transpose8(r);
    float* d = o + 8 * i0;
    for (int j = 0; j < 8; ++j) _mm256_stream_ps(d + 8 * j, r[j]);
  }
#endif
  for (std::size_t i = i0; i < n; ++i)
  {
    const float t[7] = {float(X[i]),  float(Y[i]),  float(Z[i]), float(QW[i]),
                        float(QX[i]), float(QY[i]), float(QZ[i])};
    float* d = o + 8 * i;
    std::memcpy(d, t, sizeof t);
    std::memcpy(d + 7, &lin[i], 4);
  }
  for (std::size_t i = 0; i < n; ++i) lin[i] = first + uint32_t(i);  // the parents are read
#if defined(__SSE2__)
  _mm_sfence();  // the streaming stores are visible before the caller goes on
#endif
}

void TMoments::merge(const TMoments& o)
{
  const double mn = std::min(minLogW, o.minLogW);
  mergeSums(o);
  minLogW = mn;
}

void TMoments::mergeSums(const TMoments& o)
{
  if (o.sw == 0) return;
  if (sw == 0)
  {
    *this = o;
    return;
  }
  TMoments a = o.maxLogW > maxLogW ? o : *this;  // the larger reference
  const TMoments& b = o.maxLogW > maxLogW ? *this : o;
  const double k = std::exp(b.maxLogW - a.maxLogW);
  a.sw += k * b.sw;
  a.sw2 += k * k * b.sw2;
  a.sx += k * b.sx, a.sy += k * b.sy, a.sz += k * b.sz;
  a.sxx += k * b.sxx, a.syy += k * b.syy, a.szz += k * b.szz;
  for (int j = 0; j < 9; ++j) a.sR[j] += k * b.sR[j];
  a.scos += k * b.scos, a.ssin += k * b.ssin;
  *this = a;
}

namespace
{
/** floor(v) clamped to [0, m] (m a whole number below 2^52), in arithmetic the vectorizer
 *  takes (std::floor and conversions to integers it does not, without -ffast-math). */
inline double floorIn(double v, double m)
{
  const double c = std::min(m, std::max(0.0, v));
  const double r = (c + 4503599627370496.0) - 4503599627370496.0;  // c rounded to nearest
  return r > c ? r - 1 : r;
}

/** The yaw of a unit quaternion, atan2(2 (w z + x y), 1 - 2 (y^2 + z^2)): Abramowitz &
 *  Stegun 4.4.49 on the first octant (|error| <= 2e-8 rad), then its symmetries. */
inline double yawOf(double qw, double qx, double qy, double qz)
{
  const double sy = 2 * (qw * qz + qx * qy), cy = 1 - 2 * (qy * qy + qz * qz);
  const double ax = std::fabs(cy), ay = std::fabs(sy);
  const double hi = std::max(ax, ay), lo = std::min(ax, ay);
  const double a = lo / std::max(hi, 1e-300), a2 = a * a;
  const double r0 =
      a * (1 + a2 * (-0.3333314528 +
                     a2 * (0.1999355085 +
                           a2 * (-0.1420889944 +
                                 a2 * (0.1065626393 +
                                       a2 * (-0.0752896400 +
                                             a2 * (0.0429096138 +
                                                   a2 * (-0.0161657367 + a2 * 0.0028662257))))))));
  const double r1 = ay > ax ? M_PI_2 - r0 : r0;
  const double r2 = cy < 0 ? M_PI - r1 : r1;
  return std::copysign(r2, sy);
}
}  // namespace

void binKeys(const TBinGrid& g, std::size_t n, const TPoseSoA& s, double* key)
{
  const double *X = s.x, *Y = s.y, *QW = s.qw, *QX = s.qx, *QY = s.qy, *QZ = s.qz;
  const double x0 = g.x0, y0 = g.y0, z0 = g.z0, icxy = 1 / g.cxy, icyaw = 1 / g.cyaw;
  const double mx = double(g.nx - 1), my = double(g.ny - 1), mz = double(g.nz - 1);
  const double nx = double(g.nx), ny = double(g.ny);
  double* __restrict K = key;
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i)
  {
    const double fx = floorIn((X[i] - x0) * icxy, mx), fy = floorIn((Y[i] - y0) * icxy, my);
    const double fz = floorIn((yawOf(QW[i], QX[i], QY[i], QZ[i]) - z0) * icyaw, mz);
    K[i] = (fz * ny + fy) * nx + fx;
  }
}

void expWeights(std::size_t n, const double* logw, double maxLogW, double* w)
{
  if (n == 0) return;
  ArrD W(w, Eigen::Index(n));
  W = (Eigen::Map<const Eigen::ArrayXd>(logw, Eigen::Index(n)) - maxLogW).exp();
}

void modeCells(const TModeGrid& g, std::size_t n, const double* logw, double maxLogW, double wMin,
               const TPoseSoA& s, double* w, double* key, double* dx, double* dy, double* dt)
{
  if (n == 0) return;
  ArrD W(w, Eigen::Index(n));
  W = (Eigen::Map<const Eigen::ArrayXd>(logw, Eigen::Index(n)) - maxLogW).exp();
  const double *X = s.x, *Y = s.y, *QW = s.qw, *QX = s.qx, *QY = s.qy, *QZ = s.qz;
  const double x0 = g.x0, y0 = g.y0, cxy = g.cxy, icxy = 1 / g.cxy;
  const double cyaw = 2 * M_PI / double(g.nt), icyaw = 1 / cyaw;
  const double mx = double(g.nx - 1), my = double(g.ny - 1), mt = double(g.nt - 1);
  const double nx = double(g.nx), nt = double(g.nt);
  double* __restrict DX = dx;
  double* __restrict DY = dy;
  double* __restrict DT = dt;
  double* __restrict K = key;
  const double* __restrict Wc = w;
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i)
  {
    const double yaw = yawOf(QW[i], QX[i], QY[i], QZ[i]);
    const double fx = floorIn((X[i] - x0) * icxy, mx);
    const double fy = floorIn((Y[i] - y0) * icxy, my);
    const double ft = floorIn((yaw + M_PI) * icyaw, mt);
    DX[i] = X[i] - (x0 + (fx + 0.5) * cxy);
    DY[i] = Y[i] - (y0 + (fy + 0.5) * cxy);
    DT[i] = yaw - (-M_PI + (ft + 0.5) * cyaw);
    K[i] = Wc[i] > wMin ? (fy * nx + fx) * nt + ft : -1.0;
  }
}

TMoments moments(std::size_t n, const double* logw, const TPoseSoA& s, const double ref[3],
                 double* w)
{
  TMoments m;
  if (n == 0) return m;
  // the extrema by a reduction, then the first index of the largest
  extrema(n, logw, m.maxLogW, m.minLogW);
  m.best = std::size_t(std::find(logw, logw + n, m.maxLogW) - logw);
  ArrD W(w, Eigen::Index(n));
  W = (Eigen::Map<const Eigen::ArrayXd>(logw, Eigen::Index(n)) - m.maxLogW).exp();
  double sw = 0, sw2 = 0, sx = 0, sy = 0, sz = 0, sxx = 0, syy = 0, szz = 0, sc = 0, ss = 0;
  double r0 = 0, r1 = 0, r2 = 0, r3 = 0, r4 = 0, r5 = 0, r6 = 0, r7 = 0, r8 = 0;
  // the arrays in locals: read through `s` in the loop, GCC gathers them lane by lane
  const double *X = s.x, *Y = s.y, *Z = s.z, *QW = s.qw, *QX = s.qx, *QY = s.qy, *QZ = s.qz;
  const double rx = ref[0], ry = ref[1], rz = ref[2];
#pragma omp simd reduction(+ : sw, sw2, sx, sy, sz, sxx, syy, szz, sc, ss, r0, r1, r2, r3, r4, r5, r6, r7, r8)
  for (std::size_t i = 0; i < n; ++i)
  {
    const double wi = w[i];
    const double dx = X[i] - rx, dy = Y[i] - ry, dz = Z[i] - rz;
    const Rot R = toMatrix(QW[i], QX[i], QY[i], QZ[i]);
    const double h = std::sqrt(R.m[0] * R.m[0] + R.m[3] * R.m[3]);
    const double ih = h > 0 ? 1.0 / h : 0.0;
    sw += wi, sw2 += wi * wi;
    sx += wi * dx, sy += wi * dy, sz += wi * dz;
    sxx += wi * dx * dx, syy += wi * dy * dy, szz += wi * dz * dz;
    sc += wi * (h > 0 ? R.m[0] * ih : 1.0), ss += wi * R.m[3] * ih;
    r0 += wi * R.m[0], r1 += wi * R.m[1], r2 += wi * R.m[2], r3 += wi * R.m[3], r4 += wi * R.m[4];
    r5 += wi * R.m[5], r6 += wi * R.m[6], r7 += wi * R.m[7], r8 += wi * R.m[8];
  }
  m.sw = sw, m.sw2 = sw2, m.sx = sx, m.sy = sy, m.sz = sz, m.sxx = sxx, m.syy = syy, m.szz = szz;
  m.scos = sc, m.ssin = ss;
  const double r[9] = {r0, r1, r2, r3, r4, r5, r6, r7, r8};
  for (int j = 0; j < 9; ++j) m.sR[j] = r[j];
  return m;
}

}  // namespace hmcl::kernels
