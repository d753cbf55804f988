// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/scan_sampling.h"

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define ALANDR_SAMPLING_AVX2 1
#include <immintrin.h>
#endif

#include <cstdint>
#include <limits>

namespace alandr
{
namespace slam
{
int samplePointsScalar(const SampleFrame& f, const Eigen::Vector2d* points, size_t n, double* terms, double& score)
{
  const double c = f.c, s = f.s, inv_res = f.inv_res, ox = f.ox, oy = f.oy, max_u = f.max_u, max_v = f.max_v;
  const float* const cells = f.cells;
  const size_t stride = f.stride;
  int used = 0;
  for (size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector2d& sp = points[i];
    const double rx = c * sp.x() - s * sp.y(), ry = s * sp.x() + c * sp.y();  // rotated point (m)
    const double u = ox + rx * inv_res, v = oy + ry * inv_res;                // cell coords, centre-based
    // Same test as floor(u) in [0, sx - 2] (NaN fails it); inside, truncation is floor and costs no libm call
    // (without SSE4.1 std::floor is not inlined).
    if (!(u >= 0.0 && v >= 0.0 && u < max_u && v < max_v))
    {
      score += f.outside;
      continue;
    }
    const int x0 = static_cast<int>(u), y0 = static_cast<int>(v);
    const double fu = x0, fv = y0;
    const float* p = cells + static_cast<size_t>(y0) * stride + x0;
    const double m00 = p[0], m10 = p[1], m01 = p[stride], m11 = p[stride + 1];
    const double a = u - fu, b = v - fv;
    // Kept in step with interpolate() (scan_matcher.cpp) and the AVX2 loop below.
    const double value = b * (a * m11 + (1 - a) * m01) + (1 - b) * (a * m10 + (1 - a) * m00);
    const double dmx = b * (m11 - m01) + (1 - b) * (m10 - m00);
    const double dmy = a * (m11 - m10) + (1 - a) * (m01 - m00);
    score += value;
    if (dmx == 0.0 && dmy == 0.0)
    {
      continue;  // no information (a flat region)
    }
    const double gx = dmx * inv_res, gy = dmy * inv_res;  // per metre
    // Eq. 13: dS/dtheta = (-sin(th) sx - cos(th) sy, cos(th) sx - sin(th) sy) = (-ry, rx)
    double* q = terms + 4 * used;
    q[0] = gx;
    q[1] = gy;
    q[2] = -gx * ry + gy * rx;
    q[3] = 1.0 - value;
    ++used;
  }
  return used;
}

#ifdef ALANDR_SAMPLING_AVX2
namespace
{
// Four points per step. Only the map lookups are gathers; the outside points' lanes sample cell 0 (their
// coordinates are zeroed first) and are dropped. The score is summed lane by lane in point order.
__attribute__((target("avx2"))) int samplePointsAvx2(const SampleFrame& f, const Eigen::Vector2d* points, size_t n,
                                                     double* terms, double& score)
{
  const __m256d vc = _mm256_set1_pd(f.c), vs = _mm256_set1_pd(f.s), vinv = _mm256_set1_pd(f.inv_res);
  const __m256d vox = _mm256_set1_pd(f.ox), voy = _mm256_set1_pd(f.oy);
  const __m256d vmax_u = _mm256_set1_pd(f.max_u), vmax_v = _mm256_set1_pd(f.max_v);
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), sign = _mm256_set1_pd(-0.0);
  const __m128i vstride = _mm_set1_epi32(static_cast<int>(f.stride));
  const float* const c00 = f.cells;
  const float* const c01 = f.cells + f.stride;
  int used = 0;
  size_t i = 0;
  for (; i + 4 <= n; i += 4)
  {
    const double* p = points[i].data();  // x0 y0 x1 y1 x2 y2 x3 y3 (a vector of Vector2d is contiguous)
    const __m256d p01 = _mm256_loadu_pd(p), p23 = _mm256_loadu_pd(p + 4);
    const __m256d x = _mm256_permute4x64_pd(_mm256_unpacklo_pd(p01, p23), 0xD8);
    const __m256d y = _mm256_permute4x64_pd(_mm256_unpackhi_pd(p01, p23), 0xD8);
    const __m256d rx = _mm256_sub_pd(_mm256_mul_pd(vc, x), _mm256_mul_pd(vs, y));
    const __m256d ry = _mm256_add_pd(_mm256_mul_pd(vs, x), _mm256_mul_pd(vc, y));
    const __m256d u = _mm256_add_pd(vox, _mm256_mul_pd(rx, vinv));
    const __m256d v = _mm256_add_pd(voy, _mm256_mul_pd(ry, vinv));
    const __m256d in =
        _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(u, zero, _CMP_GE_OQ), _mm256_cmp_pd(v, zero, _CMP_GE_OQ)),
                      _mm256_and_pd(_mm256_cmp_pd(u, vmax_u, _CMP_LT_OQ), _mm256_cmp_pd(v, vmax_v, _CMP_LT_OQ)));
    const int in_mask = _mm256_movemask_pd(in);
    if (in_mask == 0)
    {
      for (int k = 0; k < 4; ++k)
      {
        score += f.outside;
      }
      continue;
    }
    const __m128i xi = _mm256_cvttpd_epi32(_mm256_and_pd(u, in));
    const __m128i yi = _mm256_cvttpd_epi32(_mm256_and_pd(v, in));
    const __m256d a = _mm256_sub_pd(u, _mm256_cvtepi32_pd(xi)), b = _mm256_sub_pd(v, _mm256_cvtepi32_pd(yi));
    const __m128i idx = _mm_add_epi32(_mm_mullo_epi32(yi, vstride), xi);
    // The two cells of a row are adjacent: one 8-byte gather per row and lane, then the pairs split.
    const __m256i lo_row = _mm256_i32gather_epi64(reinterpret_cast<const long long*>(c00), idx, 4);
    const __m256i hi_row = _mm256_i32gather_epi64(reinterpret_cast<const long long*>(c01), idx, 4);
    const __m256i split = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
    const __m256 lo = _mm256_castsi256_ps(_mm256_permutevar8x32_epi32(lo_row, split));
    const __m256 hi = _mm256_castsi256_ps(_mm256_permutevar8x32_epi32(hi_row, split));
    const __m256d m00 = _mm256_cvtps_pd(_mm256_castps256_ps128(lo));
    const __m256d m10 = _mm256_cvtps_pd(_mm256_extractf128_ps(lo, 1));
    const __m256d m01 = _mm256_cvtps_pd(_mm256_castps256_ps128(hi));
    const __m256d m11 = _mm256_cvtps_pd(_mm256_extractf128_ps(hi, 1));
    const __m256d na = _mm256_sub_pd(one, a), nb = _mm256_sub_pd(one, b);
    const __m256d value =
        _mm256_add_pd(_mm256_mul_pd(b, _mm256_add_pd(_mm256_mul_pd(a, m11), _mm256_mul_pd(na, m01))),
                      _mm256_mul_pd(nb, _mm256_add_pd(_mm256_mul_pd(a, m10), _mm256_mul_pd(na, m00))));
    const __m256d dmx =
        _mm256_add_pd(_mm256_mul_pd(b, _mm256_sub_pd(m11, m01)), _mm256_mul_pd(nb, _mm256_sub_pd(m10, m00)));
    const __m256d dmy =
        _mm256_add_pd(_mm256_mul_pd(a, _mm256_sub_pd(m11, m10)), _mm256_mul_pd(na, _mm256_sub_pd(m01, m00)));
    const __m256d flat = _mm256_and_pd(_mm256_cmp_pd(dmx, zero, _CMP_EQ_OQ), _mm256_cmp_pd(dmy, zero, _CMP_EQ_OQ));
    const int keep_mask = in_mask & ~_mm256_movemask_pd(flat);
    const __m256d gx = _mm256_mul_pd(dmx, vinv), gy = _mm256_mul_pd(dmy, vinv);
    const __m256d jt = _mm256_add_pd(_mm256_mul_pd(_mm256_xor_pd(gx, sign), ry), _mm256_mul_pd(gy, rx));
    const __m256d resid = _mm256_sub_pd(one, value);
    // Transpose (gx, gy, jt, resid) x 4 lanes into one row of 4 doubles per point.
    const __m256d t0 = _mm256_unpacklo_pd(gx, gy), t1 = _mm256_unpackhi_pd(gx, gy);
    const __m256d t2 = _mm256_unpacklo_pd(jt, resid), t3 = _mm256_unpackhi_pd(jt, resid);
    const __m256d rows[4] = {_mm256_permute2f128_pd(t0, t2, 0x20), _mm256_permute2f128_pd(t1, t3, 0x20),
                             _mm256_permute2f128_pd(t0, t2, 0x31), _mm256_permute2f128_pd(t1, t3, 0x31)};
    alignas(32) double values[4];
    _mm256_store_pd(values, value);
    for (int k = 0; k < 4; ++k)
    {
      score += ((in_mask >> k) & 1) ? values[k] : f.outside;
      _mm256_storeu_pd(terms + 4 * used, rows[k]);
      used += (keep_mask >> k) & 1;
    }
  }
  return used + samplePointsScalar(f, points + i, n - i, terms + 4 * used, score);
}
}  // namespace
#endif

bool samplingUsesAvx2()
{
#ifdef ALANDR_SAMPLING_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
#else
  return false;
#endif
}

int samplePoints(const SampleFrame& f, const Eigen::Vector2d* points, size_t n, double* terms, double& score)
{
#ifdef ALANDR_SAMPLING_AVX2
  // The gathers index cells with 32-bit integers.
  const double cells = static_cast<double>(f.stride) * (f.max_v + 1.0);
  if (samplingUsesAvx2() && cells < static_cast<double>(std::numeric_limits<int32_t>::max()))
  {
    return samplePointsAvx2(f, points, n, terms, score);
  }
#endif
  return samplePointsScalar(f, points, n, terms, score);
}
}  // namespace slam
}  // namespace alandr
