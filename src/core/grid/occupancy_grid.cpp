// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/grid/occupancy_grid.h"

#include "alandr/grid/bresenham.h"

#include <sys/mman.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <new>
#include <stdexcept>

namespace alandr
{
namespace grid
{
namespace
{
constexpr int LUT_STEPS_PER_UNIT = 1000;
constexpr float SAT_STEPS = 256.0f;
constexpr float SAT_MAX = 8.0f;
constexpr double SAT_GAIN = 3.0;  // a sparsely hit wall (S ~ 0.7) reads ~0.9, so residuals at the optimum are small

float logit(double p)
{
  return static_cast<float>(std::log(p / (1.0 - p)));
}

/// Probability by quantised log-odds, one table per clamp for every grid: its 2 * clamp * LUT_STEPS_PER_UNIT + 3 exp()
/// calls were most of the construction of a small grid (0.2 ms per grid, three per new submap).
std::shared_ptr<const std::vector<float>> probabilityTable(double clamp)
{
  static std::mutex mutex;
  static std::map<double, std::shared_ptr<const std::vector<float>>> tables;
  std::lock_guard<std::mutex> lock(mutex);
  std::shared_ptr<const std::vector<float>>& table = tables[clamp];
  if (!table)
  {
    // One spare entry on each side: walkFree indexes the table without a bounds test.
    const int half = static_cast<int>(std::ceil(clamp * LUT_STEPS_PER_UNIT)) + 1;
    auto t = std::make_shared<std::vector<float>>(static_cast<size_t>(2 * half + 1));
    for (int k = -half; k <= half; ++k)
    {
      const double l = static_cast<double>(k) / LUT_STEPS_PER_UNIT;
      (*t)[static_cast<size_t>(k + half)] = static_cast<float>(1.0 - 1.0 / (1.0 + std::exp(l)));
    }
    table = t;
  }
  return table;
}

/// 1 - exp(-S) by quantised S (the smoothed field's saturation), built once.
const std::vector<float>& saturationTable()
{
  static const std::vector<float> table = []
  {
    std::vector<float> t(static_cast<size_t>(SAT_MAX * SAT_STEPS) + 1);
    for (size_t k = 0; k < t.size(); ++k)
    {
      t[k] = static_cast<float>(1.0 - std::exp(-SAT_GAIN * static_cast<double>(k) / SAT_STEPS));
    }
    return t;
  }();
  return table;
}
}  // namespace

template <typename T>
T* HugePageAllocator<T>::allocate(size_t n)
{
  const size_t bytes = n * sizeof(T);
  constexpr size_t HUGE_PAGE = 2u << 20;
  void* p = nullptr;
  if (bytes >= 2 * HUGE_PAGE)
  {
    if (posix_memalign(&p, HUGE_PAGE, (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE) != 0)
    {
      throw std::bad_alloc();
    }
#ifdef MADV_HUGEPAGE
    madvise(p, bytes, MADV_HUGEPAGE);
#endif
  }
  else
  {
    p = std::malloc(bytes == 0 ? 1 : bytes);
    if (!p)
    {
      throw std::bad_alloc();
    }
  }
  return static_cast<T*>(p);
}

template <typename T>
void HugePageAllocator<T>::deallocate(T* p, size_t) noexcept
{
  std::free(p);
}

template struct HugePageAllocator<Cell>;
template struct HugePageAllocator<float>;

OccupancyGrid::OccupancyGrid(const MapLimits& limits, const OccupancyGridParams& params)
    : limits_(limits), params_(params)
{
  if (!(params.update_factor_free > 0.0 && params.update_factor_free < 0.5))
  {
    throw std::invalid_argument("OccupancyGrid: update_factor_free " + std::to_string(params.update_factor_free) +
                                " must be in (0, 0.5)");
  }
  if (!(params.update_factor_occupied > 0.5 && params.update_factor_occupied < 1.0))
  {
    throw std::invalid_argument("OccupancyGrid: update_factor_occupied " +
                                std::to_string(params.update_factor_occupied) + " must be in (0.5, 1)");
  }
  if (!(params.logodds_clamp > 0.0))
  {
    throw std::invalid_argument("OccupancyGrid: logodds_clamp must be > 0");
  }
  if (!(params.free_margin_m >= 0.0) || !std::isfinite(params.free_margin_m))
  {
    throw std::invalid_argument("OccupancyGrid: free_margin_m " + std::to_string(params.free_margin_m) +
                                " must be finite and >= 0");
  }
  l_free_ = logit(params.update_factor_free);
  l_occ_ = logit(params.update_factor_occupied);
  const size_t n = static_cast<size_t>(limits.sizeX()) * static_cast<size_t>(limits.sizeY());
  cells_.assign(n, Cell());
  match_.assign(n, unknownMatchValue());
  if (params_.smooth_match_field)
  {
    field_sum_.assign(n, 0.0f);
  }
  // Gaussian, sigma = 1 cell; sum over a straight line through the centre row = 1 so a wall reads about 1.
  double line = 0.0;
  for (int d = -2; d <= 2; ++d)
  {
    line += std::exp(-0.5 * d * d);
  }
  for (int dy = -2; dy <= 2; ++dy)
  {
    for (int dx = -2; dx <= 2; ++dx)
    {
      kernel_[dy + 2][dx + 2] = static_cast<float>(std::exp(-0.5 * (dx * dx + dy * dy)) / line);
    }
  }
  lut_scale_ = static_cast<float>(LUT_STEPS_PER_UNIT);
  lut_ = probabilityTable(params.logodds_clamp);
}

void OccupancyGrid::beginScan()
{
  scan_mark_ += 2;
  if (scan_mark_ < 2)  // wrapped around after 2^31 scans
  {
    for (auto& c : cells_)
    {
      c.mark = 0;
    }
    scan_mark_ = 2;
  }
}

void OccupancyGrid::setLogOdds(int index, Cell& cell, float l)
{
  const float c = static_cast<float>(params_.logodds_clamp);
  l = std::min(c, std::max(-c, l));
  const float old = cell.logodds;
  cell.logodds = l;
  if (!params_.smooth_match_field)
  {
    match_[static_cast<size_t>(index)] = probabilityOf(l);
    return;
  }
  if (old > 0.0f || l > 0.0f)
  {
    const float delta =
        std::max(0.0f, 2.0f * probabilityOf(l) - 1.0f) - std::max(0.0f, 2.0f * probabilityOf(old) - 1.0f);
    if (delta != 0.0f)
    {
      splat(index, delta);
    }
  }
}

void OccupancyGrid::splat(int index, float delta)
{
  const int sx = limits_.sizeX(), sy = limits_.sizeY();
  const int x = index % sx, y = index / sx;
  const std::vector<float>& sat_table = saturationTable();
  const float* sat = sat_table.data();
  const float sat_max = static_cast<float>(sat_table.size() - 1);
  // The kernel window clipped to the grid once, so that the cell loop has no bounds test.
  const int dx_lo = std::max(-2, -x), dx_hi = std::min(2, sx - 1 - x);
  const int dy_lo = std::max(-2, -y), dy_hi = std::min(2, sy - 1 - y);
  // Per cell: S = max(0, S + delta * kernel), match = sat_lut[min(S * SAT_STEPS + 0.5, last entry)] (S >= 0, so the
  // truncation is the rounding and the minimum may be taken before it).
  for (int dy = dy_lo; dy <= dy_hi; ++dy)
  {
    const size_t row = static_cast<size_t>(y + dy) * static_cast<size_t>(sx) + static_cast<size_t>(x);
    float* sum = field_sum_.data() + row;
    float* match = match_.data() + row;
    const float* k = kernel_[dy + 2] + 2;
    int dx = dx_lo;
#if defined(__SSE2__)
    if (dx_hi - dx_lo == 4)
    {
      // The first four cells of the row in SSE2 lanes, the same operations in the same order as the scalar loop.
      const __m128 added = _mm_add_ps(_mm_loadu_ps(sum + dx), _mm_mul_ps(_mm_set1_ps(delta), _mm_loadu_ps(k + dx)));
      const __m128 s4 = _mm_max_ps(added, _mm_setzero_ps());
      _mm_storeu_ps(sum + dx, s4);
      const __m128 scaled = _mm_add_ps(_mm_mul_ps(s4, _mm_set1_ps(SAT_STEPS)), _mm_set1_ps(0.5f));
      alignas(16) int32_t idx[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(idx), _mm_cvttps_epi32(_mm_min_ps(scaled, _mm_set1_ps(sat_max))));
      for (int j = 0; j < 4; ++j)
      {
        match[dx + j] = sat[idx[j]];
      }
      dx += 4;
    }
#endif
    for (; dx <= dx_hi; ++dx)
    {
      const float s = std::max(0.0f, sum[dx] + delta * k[dx]);
      sum[dx] = s;
      match[dx] = sat[static_cast<int>(std::min(s * SAT_STEPS + 0.5f, sat_max))];
    }
  }
}

void OccupancyGrid::updateFree(int index)
{
  Cell& c = cells_[static_cast<size_t>(index)];
  if ((c.mark | 1u) == (scan_mark_ | 1u))
  {
    return;  // already touched by this scan (free or end cell)
  }
  c.mark = scan_mark_;
  setLogOdds(index, c, c.logodds + l_free_);
}

void OccupancyGrid::updateOccupied(int index)
{
  Cell& c = cells_[static_cast<size_t>(index)];
  if (c.mark == (scan_mark_ | 1u))
  {
    return;
  }
  float l = c.logodds;
  if (c.mark == scan_mark_)
  {
    l -= l_free_;  // an end cell overrides a free crossing of the same scan
  }
  c.mark = scan_mark_ | 1u;
  setLogOdds(index, c, l + l_occ_);
}

void OccupancyGrid::integrateRay(const Eigen::Vector2d& from_map, const Eigen::Vector2d& to_map, bool hit)
{
  const int x0 = static_cast<int>(std::floor(from_map.x()));
  const int y0 = static_cast<int>(std::floor(from_map.y()));
  const int x1 = static_cast<int>(std::floor(to_map.x()));
  const int y1 = static_cast<int>(std::floor(to_map.y()));
  const int sx = limits_.sizeX(), sy = limits_.sizeY();
  // The free walk's end: the end cell, or for a hit the cell free_margin_m short of the end point (the sensor cell
  // when the ray is shorter; the walk excludes its end cell either way).
  int fx = x1, fy = y1;
  if (hit && params_.free_margin_m > 0.0)
  {
    const Eigen::Vector2d ray = to_map - from_map;
    const double length = ray.norm(), margin = params_.free_margin_m / limits_.resolution();
    const Eigen::Vector2d free_end = length > margin ? Eigen::Vector2d(to_map - ray * (margin / length)) : from_map;
    fx = static_cast<int>(std::floor(free_end.x()));
    fy = static_cast<int>(std::floor(free_end.y()));
  }
  if (params_.smooth_match_field)
  {
    walkFree<true>(x0, y0, fx, fy);
  }
  else
  {
    walkFree<false>(x0, y0, fx, fy);
  }
  if (x1 >= 0 && y1 >= 0 && x1 < sx && y1 < sy)
  {
    if (hit)
    {
      updateOccupied(y1 * sx + x1);
    }
    else
    {
      updateFree(y1 * sx + x1);
    }
  }
}

template <bool SMOOTH>
void OccupancyGrid::walkFree(int x0, int y0, int x1, int y1)
{
  const int sx = limits_.sizeX(), sy = limits_.sizeY();
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const int stepx = x0 < x1 ? 1 : -1, stepy = y0 < y1 ? 1 : -1;
  // Both ends inside (the usual case, the map grows ahead of the scan): no bounds test per cell.
  const bool inside = x0 >= 0 && y0 >= 0 && x0 < sx && y0 < sy && x1 >= 0 && y1 >= 0 && x1 < sx && y1 < sy;
  // Members copied to locals: the float stores into cells could alias them and would force a reload per cell.
  const float low = -static_cast<float>(params_.logodds_clamp);
  const float l_free = l_free_, lut_scale = lut_scale_;
  // |l| <= clamp here, and the table has a spare entry beyond round(clamp * lut_scale) on each side, so the index
  // needs no bounds test (probabilityOf's rounding: half away from zero).
  const float* lut_mid = lut_->data() + lut_->size() / 2;
  const uint32_t mark = scan_mark_;
  Cell* cells = cells_.data();
  float* match = match_.data();
  // Free update of one crossed cell (hot spot of the map update). A cell already at the clamp keeps its value, and
  // then neither the matching field nor its cache line is touched.
  auto free_cell = [&](ptrdiff_t i)
  {
    Cell& c = cells[i];
    if ((c.mark | 1u) == (mark | 1u))
    {
      return;
    }
    c.mark = mark;
    const float old = c.logodds;
    const float l = std::max(low, old + l_free);
    if (l == old)
    {
      return;
    }
    if (SMOOTH)
    {
      if (old > 0.0f)
      {
        setLogOdds(static_cast<int>(i), c, l);  // the occupied part changes: update the matching field
      }
      else
      {
        c.logodds = l;
      }
    }
    else
    {
      c.logodds = l;
      match[i] = lut_mid[static_cast<int>(l * lut_scale + std::copysign(0.5f, l))];
    }
  };
  int err = dx + dy;
  // Bresenham (all-octant form): visits every cell from the sensor cell up to, excluding, the end cell. Along the
  // major axis it steps every time (x when dx >= |dy|, else y), so with both ends inside the loop below runs on a
  // linear index with one data-dependent step, visiting exactly the cells of the general loop. The minor step is
  // taken without a branch (its pattern along the line defeats the branch predictor): the test on err is kept as
  // the sign of f, whose arithmetic shift is the all-ones mask of the step.
  if (inside)
  {
    ptrdiff_t i = static_cast<ptrdiff_t>(y0) * sx + x0;
    const ptrdiff_t di = stepx, dj = static_cast<ptrdiff_t>(stepy) * sx;
    if (dx >= -dy)
    {
      int f = 2 * err - dx - 1;  // < 0 exactly when 2 err <= dx
      for (int k = 0; k < dx; ++k)
      {
        free_cell(i);
        const int minor = f >> 31;
        f += 2 * dy + (2 * dx & minor);
        i += di + (dj & minor);
      }
    }
    else
    {
      int f = dy - 1 - 2 * err;  // < 0 exactly when 2 err >= dy
      for (int k = 0; k < -dy; ++k)
      {
        free_cell(i);
        const int minor = f >> 31;
        f -= 2 * dx + (2 * dy & minor);
        i += dj + (di & minor);
      }
    }
    return;
  }
  forEachLineCell(x0, y0, x1, y1,
                  [&](int x, int y)
                  {
                    if (x >= 0 && y >= 0 && x < sx && y < sy)
                    {
                      free_cell(y * sx + x);
                    }
                  });
}

void OccupancyGrid::grow(int add_left, int add_bottom, int add_right, int add_top)
{
  if (add_left < 0 || add_bottom < 0 || add_right < 0 || add_top < 0)
  {
    throw std::invalid_argument("OccupancyGrid::grow: negative growth");
  }
  reframe(-add_left, -add_bottom, limits_.sizeX() + add_left + add_right, limits_.sizeY() + add_bottom + add_top);
}

void OccupancyGrid::crop(const Eigen::AlignedBox2i& keep)
{
  Eigen::AlignedBox2i box = keep.intersection(
      Eigen::AlignedBox2i(Eigen::Vector2i::Zero(), Eigen::Vector2i(limits_.sizeX() - 1, limits_.sizeY() - 1)));
  if (box.isEmpty())
  {
    box = Eigen::AlignedBox2i(Eigen::Vector2i::Zero(), Eigen::Vector2i::Zero());
  }
  reframe(box.min().x(), box.min().y(), box.sizes().x() + 1, box.sizes().y() + 1);
}

void OccupancyGrid::reframe(int x0, int y0, int nx, int ny)
{
  const int old_x = limits_.sizeX(), old_y = limits_.sizeY();
  const size_t n = static_cast<size_t>(nx) * static_cast<size_t>(ny);
  std::vector<Cell, HugePageAllocator<Cell>> cells(n);
  std::vector<float, HugePageAllocator<float>> match(n, unknownMatchValue());
  std::vector<float, HugePageAllocator<float>> sum(field_sum_.empty() ? 0 : n, 0.0f);
  // The old cells inside the new frame, row by row: old x in [xa, xb), old y in [ya, yb).
  const int xa = std::max(0, x0), xb = std::min(old_x, x0 + nx);
  const int ya = std::max(0, y0), yb = std::min(old_y, y0 + ny);
  for (int y = ya; y < yb && xa < xb; ++y)
  {
    const long from = static_cast<long>(y) * old_x + xa;
    const long to = static_cast<long>(y - y0) * nx + (xa - x0);
    std::copy(cells_.begin() + from, cells_.begin() + from + (xb - xa), cells.begin() + to);
    std::copy(match_.begin() + from, match_.begin() + from + (xb - xa), match.begin() + to);
    if (!field_sum_.empty())
    {
      std::copy(field_sum_.begin() + from, field_sum_.begin() + from + (xb - xa), sum.begin() + to);
    }
  }
  limits_ = MapLimits(limits_.resolution(), limits_.origin() + Eigen::Vector2d(x0, y0) * limits_.resolution(), nx, ny);
  cells_.swap(cells);
  match_.swap(match);
  field_sum_.swap(sum);
}

void OccupancyGrid::clear()
{
  std::fill(cells_.begin(), cells_.end(), Cell());
  std::fill(match_.begin(), match_.end(), unknownMatchValue());
  std::fill(field_sum_.begin(), field_sum_.end(), 0.0f);
}
Eigen::AlignedBox2i OccupancyGrid::knownCells() const
{
  Eigen::AlignedBox2i box;
  for (int y = 0; y < limits_.sizeY(); ++y)
  {
    for (int x = 0; x < limits_.sizeX(); ++x)
    {
      if (isKnown(x, y))
      {
        box.extend(Eigen::Vector2i(x, y));
      }
    }
  }
  return box;
}

}  // namespace grid
}  // namespace alandr
