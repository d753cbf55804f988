// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/slam/correlative_matcher.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "alandr/common/angles.h"
#include "alandr/common/param_check.h"

namespace alandr
{
namespace slam
{
namespace
{
/// Quantisation of probabilities to bytes: value = round(255 p); a score is a sum of values / (255 n).
constexpr int VALUE_MAX = 255;
/// Continuous cell coordinates are clamped to this before flooring, so that a far point cannot overflow an int;
/// such a point is far outside every grid and scores the unknown value either way.
constexpr double CELL_CLAMP = 1e7;
constexpr int MAX_DEPTH = 12;

void require(bool ok, const std::string& name, double value, const std::string& rule)
{
  requireParam(ok, "correlative matcher parameter", name, value, rule);
}

/// Cell of the world point (x, y): MapLimits::cellIndex with the division replaced by a product and the coordinates
/// clamped (CELL_CLAMP). The search and scoreAt both use it, so that they discretise a pose alike.
inline Eigen::Vector2i cellOf(const Eigen::Vector2d& origin, double inv_res, double x, double y)
{
  const double u = std::min(CELL_CLAMP, std::max(-CELL_CLAMP, (x - origin.x()) * inv_res));
  const double v = std::min(CELL_CLAMP, std::max(-CELL_CLAMP, (y - origin.y()) * inv_res));
  return Eigen::Vector2i(static_cast<int>(std::floor(u)), static_cast<int>(std::floor(v)));
}

uint8_t quantize(double p)
{
  return static_cast<uint8_t>(std::lround(std::min(1.0, std::max(0.0, p)) * VALUE_MAX));
}

/// out[j] = max(a[j], b[j]) for j < n: one pass of the max-grid construction (vectorised by the compiler).
void maxOfRows(const uint8_t* a, const uint8_t* b, uint8_t* out, int n)
{
  for (int j = 0; j < n; ++j)
  {
    out[j] = std::max(a[j], b[j]);
  }
}

/// Smallest integer sum s with s / denominator >= min_score (computed as the score is, so that the integer test
/// "sum >= s" and the double test "score >= min_score" agree).
int minimumSum(double min_score, long denominator)
{
  const double d = static_cast<double>(denominator);
  long s = static_cast<long>(std::ceil(min_score * d));
  while (s > 0 && static_cast<double>(s - 1) / d >= min_score)
  {
    --s;
  }
  while (static_cast<double>(s) / d < min_score)
  {
    ++s;
  }
  return static_cast<int>(s);
}

/// The part of the grid's cells that was ever updated (its bounding box); the rest is unknown, as everything outside
/// the grid is. A grid with no such cell gives its first cell alone. 'first': the box's first cell in the grid.
grid::MapLimits knownPart(const grid::OccupancyGrid& grid, Eigen::Vector2i& first)
{
  Eigen::AlignedBox2i box = grid.knownCells();
  if (box.isEmpty())
  {
    box = Eigen::AlignedBox2i(Eigen::Vector2i::Zero(), Eigen::Vector2i::Zero());
  }
  first = box.min();
  const grid::MapLimits& l = grid.limits();
  return grid::MapLimits(l.resolution(), l.mapToWorld(first.cast<double>()), box.sizes().x() + 1, box.sizes().y() + 1);
}
}  // namespace

void CorrelativeMatcherParams::validate() const
{
  require(std::isfinite(linear_window_m) && linear_window_m >= 0.0, "linear_window_m", linear_window_m,
          "must be finite and >= 0");
  require(std::isfinite(angular_window_rad) && angular_window_rad >= 0.0 && angular_window_rad <= M_PI,
          "angular_window_rad", angular_window_rad, "must be in [0, pi]");
  require(std::isfinite(angular_step_rad) && angular_step_rad >= 0.0, "angular_step_rad", angular_step_rad,
          "must be finite and >= 0 (0: from the scan)");
  require(branch_and_bound_depth >= 1 && branch_and_bound_depth <= MAX_DEPTH, "branch_and_bound_depth",
          branch_and_bound_depth, "must be in [1, " + std::to_string(MAX_DEPTH) + "]");
  require(min_score >= 0.0 && min_score <= 1.0, "min_score", min_score, "must be in [0, 1]");
  require(unknown_probability >= 0.0 && unknown_probability <= 1.0, "unknown_probability", unknown_probability,
          "must be in [0, 1]");
}

/// A node of the search tree: heading index, lower-left lattice offset of its block (cells), and its score (sum of
/// values at its level: the exact score on level 0, an upper bound of its block's leaves above).
struct CorrelativeMatcher::Candidate
{
  int heading = -1;
  int dx = 0;
  int dy = 0;
  int score = 0;
};

/// The lattice of one query: offset (i, j) at heading k is the pose (translation + (i, j) * resolution, headings[k]).
struct CorrelativeMatcher::Lattice
{
  std::vector<double> headings;
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  int min_x = 0, max_x = 0, min_y = 0, max_y = 0;  ///< offsets, inclusive
  double angular_step = 0.0;
  Pose2D not_found_pose;
  bool window = false;  ///< match()'s window around a seed: its border is an edge (CorrelativeMatch::at_window_edge)
};

/// The scan's points at every heading of a query, as cells for offset (0, 0): those that no offset of the window moves
/// off the stored layout as linear indices (scored without a bounds test), the others as cells.
struct CorrelativeMatcher::ScanCells
{
  std::vector<int> fast;
  std::vector<Eigen::Vector2i> slow;
  std::vector<size_t> fast_begin{0}, slow_begin{0};  ///< heading k's points: [begin[k], begin[k + 1])
};

CorrelativeMatcher::CorrelativeMatcher(const grid::OccupancyGrid& grid, const CorrelativeMatcherParams& params)
    : params_(params)
{
  params_.validate();
  unknown_value_ = quantize(params_.unknown_probability);
  Eigen::Vector2i first;
  limits_ = knownPart(grid, first);
  const int sx = limits_.sizeX(), sy = limits_.sizeY();
  pad_ = (1 << (params_.branch_and_bound_depth - 1)) - 1;
  stride_ = sx + pad_;
  rows_ = sy + pad_;
  const size_t cells = static_cast<size_t>(stride_) * static_cast<size_t>(rows_);
  levels_.assign(static_cast<size_t>(params_.branch_and_bound_depth), MaxGrid(cells, unknown_value_));

  // Level 0: the map itself, quantised.
  for (int y = 0; y < sy; ++y)
  {
    uint8_t* row = levels_[0].data() + static_cast<size_t>(y + pad_) * stride_ + pad_;
    for (int x = 0; x < sx; ++x)
    {
      const int gx = x + first.x(), gy = y + first.y();
      row[x] = grid.isKnown(gx, gy) ? quantize(grid.probability(gx, gy)) : unknown_value_;
    }
  }

  // Level h from level h-1 (width w = 2 wp): the maximum over [x, x + w) is the larger of those over [x, x + wp) and
  // [x + wp, x + w), along x for every row of level h-1, then along y for every column of that. A window of level
  // h-1 that starts beyond the stored range lies wholly off the map and holds the unknown value. Each pass is an
  // element-wise maximum of two byte rows (maxOfRows).
  std::vector<uint8_t> line, rows(cells);
  const std::vector<uint8_t> unknown_row(static_cast<size_t>(stride_), unknown_value_);
  for (size_t h = 1; h < levels_.size(); ++h)
  {
    const MaxGrid& prev = levels_[h - 1];
    MaxGrid& g = levels_[h];
    const int wp = 1 << (h - 1);
    // Along x: line is a row of level h-1, padded with the unknown value at its end.
    line.assign(static_cast<size_t>(stride_ + wp), unknown_value_);
    for (int y = 0; y < rows_; ++y)
    {
      std::copy_n(prev.data() + static_cast<size_t>(y) * stride_, stride_, line.data());
      maxOfRows(line.data(), line.data() + wp, rows.data() + static_cast<size_t>(y) * stride_, stride_);
    }
    // Along y: row k from rows k and k + wp of 'rows'.
    for (int k = 0; k < rows_; ++k)
    {
      const uint8_t* upper = k + wp < rows_ ? rows.data() + static_cast<size_t>(k + wp) * stride_ : unknown_row.data();
      maxOfRows(rows.data() + static_cast<size_t>(k) * stride_, upper, g.data() + static_cast<size_t>(k) * stride_,
                stride_);
    }
  }
}

size_t CorrelativeMatcher::memoryBytes() const
{
  size_t bytes = 0;
  for (const MaxGrid& g : levels_)
  {
    bytes += g.size();
  }
  return bytes;
}

double CorrelativeMatcher::angularStep(const std::vector<Eigen::Vector2d>& points_base) const
{
  if (params_.angular_step_rad > 0.0)
  {
    return params_.angular_step_rad;
  }
  // Hess et al. 2016, sec. V-A: the step at which the farthest point (range d) moves by one cell r along its
  // circle, from the law of cosines r^2 = 2 d^2 (1 - cos step). d >= r keeps the argument of acos in [-1, 1].
  const double r = limits_.resolution();
  double d = r;
  for (const Eigen::Vector2d& p : points_base)
  {
    if (p.allFinite())
    {
      d = std::max(d, p.norm());
    }
  }
  return std::acos(1.0 - (r * r) / (2.0 * d * d));
}

uint8_t CorrelativeMatcher::valueAt(const MaxGrid& level, int x, int y) const
{
  // One unsigned comparison per axis tests 0 <= index < size.
  const int ix = x + pad_, iy = y + pad_;
  return static_cast<unsigned>(ix) < static_cast<unsigned>(stride_) &&
                 static_cast<unsigned>(iy) < static_cast<unsigned>(rows_)
             ? level[static_cast<size_t>(iy) * stride_ + ix]
             : unknown_value_;
}

int CorrelativeMatcher::scoreCells(const MaxGrid& level, const ScanCells& cells, size_t k, int dx, int dy) const
{
  // A fast point's index plus the offset's stays on the layout (ScanCells), though the offset's alone may not.
  const uint8_t* v = level.data();
  const int offset = dy * stride_ + dx;
  int sum = 0;
  for (size_t i = cells.fast_begin[k]; i < cells.fast_begin[k + 1]; ++i)
  {
    sum += v[cells.fast[i] + offset];
  }
  for (size_t i = cells.slow_begin[k]; i < cells.slow_begin[k + 1]; ++i)
  {
    sum += valueAt(level, cells.slow[i].x() + dx, cells.slow[i].y() + dy);
  }
  return sum;
}

double CorrelativeMatcher::scoreAt(const std::vector<Eigen::Vector2d>& points_base, const Pose2D& pose) const
{
  const MaxGrid& base = levels_[0];
  const double inv_res = 1.0 / limits_.resolution();
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  long sum = 0, n = 0;
  for (const Eigen::Vector2d& p : points_base)
  {
    if (!p.allFinite())
    {
      continue;
    }
    // transformPoint(pose, p), with the sine and cosine taken once.
    const Eigen::Vector2i cell =
        cellOf(limits_.origin(), inv_res, pose.x + c * p.x() - s * p.y(), pose.y + s * p.x() + c * p.y());
    sum += valueAt(base, cell.x(), cell.y());
    ++n;
  }
  return n == 0 ? 0.0 : static_cast<double>(sum) / (static_cast<double>(VALUE_MAX) * static_cast<double>(n));
}

CorrelativeMatch CorrelativeMatcher::match(const std::vector<Eigen::Vector2d>& points_base, const Pose2D& seed) const
{
  return match(points_base, seed, params_.linear_window_m, params_.angular_window_rad);
}

CorrelativeMatch CorrelativeMatcher::match(const std::vector<Eigen::Vector2d>& points_base, const Pose2D& seed,
                                           double linear_window_m, double angular_window_rad) const
{
  CorrelativeMatcherParams windows = params_;
  windows.linear_window_m = linear_window_m;
  windows.angular_window_rad = angular_window_rad;
  windows.validate();
  Lattice lattice;
  lattice.angular_step = angularStep(points_base);
  const int k_max = static_cast<int>(std::ceil(angular_window_rad / lattice.angular_step - 1e-9));
  for (int k = -k_max; k <= k_max; ++k)
  {
    lattice.headings.push_back(normalizeAngle(seed.theta + k * lattice.angular_step));
  }
  // The small tolerance keeps a window that is a whole number of cells (1.0 m / 0.05 m) from gaining a cell by
  // rounding.
  const int n = static_cast<int>(std::ceil(linear_window_m / limits_.resolution() - 1e-9));
  lattice.min_x = lattice.min_y = -n;
  lattice.max_x = lattice.max_y = n;
  lattice.translation = Eigen::Vector2d(seed.x, seed.y);
  lattice.not_found_pose = seed;
  lattice.window = true;
  return search(points_base, lattice);
}

CorrelativeMatch CorrelativeMatcher::matchGlobal(const std::vector<Eigen::Vector2d>& points_base) const
{
  Lattice lattice;
  const int m = static_cast<int>(std::ceil(2.0 * M_PI / angularStep(points_base) - 1e-9));
  lattice.angular_step = 2.0 * M_PI / m;
  for (int k = 0; k < m; ++k)
  {
    lattice.headings.push_back(normalizeAngle(k * lattice.angular_step));
  }
  lattice.translation = limits_.cellCenter(Eigen::Vector2i(0, 0));
  lattice.min_x = lattice.min_y = 0;
  lattice.max_x = limits_.sizeX() - 1;
  lattice.max_y = limits_.sizeY() - 1;
  return search(points_base, lattice);
}

CorrelativeMatch CorrelativeMatcher::search(const std::vector<Eigen::Vector2d>& points_base,
                                            const Lattice& lattice) const
{
  CorrelativeMatch result;
  result.pose = lattice.not_found_pose;
  result.angular_step_rad = lattice.angular_step;
  const long nx = lattice.max_x - lattice.min_x + 1, ny = lattice.max_y - lattice.min_y + 1;
  result.lattice_size = static_cast<long>(lattice.headings.size()) * nx * ny;

  std::vector<Eigen::Vector2d> points;
  points.reserve(points_base.size());
  for (const Eigen::Vector2d& p : points_base)
  {
    if (p.allFinite())
    {
      points.push_back(p);
    }
  }
  const size_t n_points = points.size();
  if (n_points == 0)
  {
    return result;
  }

  // Step 2: the points' cells at every heading for offset (0, 0); offset (i, j) adds (i, j) to every cell, which is
  // what makes one-cell translation steps exact and cheap. A point that stays on the stored layout at every offset of
  // the window is kept as its linear index.
  ScanCells cells;
  cells.fast.reserve(lattice.headings.size() * n_points);
  const double inv_res = 1.0 / limits_.resolution();
  for (size_t k = 0; k < lattice.headings.size(); ++k)
  {
    const double c = std::cos(lattice.headings[k]), s = std::sin(lattice.headings[k]);
    for (const Eigen::Vector2d& p : points)
    {
      const Eigen::Vector2i cell = cellOf(limits_.origin(), inv_res, lattice.translation.x() + c * p.x() - s * p.y(),
                                          lattice.translation.y() + s * p.x() + c * p.y());
      const int x = cell.x() + pad_, y = cell.y() + pad_;
      if (x + lattice.min_x >= 0 && x + lattice.max_x < stride_ && y + lattice.min_y >= 0 && y + lattice.max_y < rows_)
      {
        cells.fast.push_back(y * stride_ + x);
      }
      else
      {
        cells.slow.push_back(cell);
      }
    }
    cells.fast_begin.push_back(cells.fast.size());
    cells.slow_begin.push_back(cells.slow.size());
  }

  // Step 3: the coarsest level's blocks, every 2^(depth-1) offsets from the window's lower-left corner, best first
  // (stable: equal bounds keep the lattice order, so the result does not depend on the sort's implementation).
  const int top = static_cast<int>(levels_.size()) - 1;
  const MaxGrid& coarsest = levels_[static_cast<size_t>(top)];
  const int width = pad_ + 1;
  std::vector<Candidate> candidates;
  for (size_t k = 0; k < lattice.headings.size(); ++k)
  {
    for (int dx = lattice.min_x; dx <= lattice.max_x; dx += width)
    {
      for (int dy = lattice.min_y; dy <= lattice.max_y; dy += width)
      {
        candidates.push_back({static_cast<int>(k), dx, dy, scoreCells(coarsest, cells, k, dx, dy)});
      }
    }
  }
  result.candidates_scored = static_cast<long>(candidates.size());
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.score > b.score; });

  // Step 4. A leaf must reach min_sum, i.e. exceed min_sum - 1.
  const long denominator = static_cast<long>(VALUE_MAX) * static_cast<long>(n_points);
  const int min_sum = minimumSum(params_.min_score, denominator);
  const Candidate best = branchAndBound(lattice, cells, candidates.data(), candidates.data() + candidates.size(), top,
                                        min_sum - 1, result.candidates_scored);
  if (best.heading >= 0)
  {
    result.found = true;
    result.score = static_cast<double>(best.score) / static_cast<double>(denominator);
    const double r = limits_.resolution();
    result.pose = Pose2D(lattice.translation.x() + best.dx * r, lattice.translation.y() + best.dy * r,
                         lattice.headings[static_cast<size_t>(best.heading)]);
    if (lattice.window)
    {
      const bool offsets = lattice.max_x > lattice.min_x && (best.dx == lattice.min_x || best.dx == lattice.max_x ||
                                                             best.dy == lattice.min_y || best.dy == lattice.max_y);
      const int last = static_cast<int>(lattice.headings.size()) - 1;
      result.at_window_edge = offsets || (last > 0 && (best.heading == 0 || best.heading == last));
    }
  }
  return result;
}

CorrelativeMatcher::Candidate CorrelativeMatcher::branchAndBound(const Lattice& lattice, const ScanCells& cells,
                                                                 const Candidate* begin, const Candidate* end,
                                                                 int level, int threshold, long& scored) const
{
  Candidate best;
  best.score = threshold;
  if (level == 0)
  {
    // Leaves, sorted: the first one is the best; it counts only when it beats the threshold.
    if (begin != end && begin->score > threshold)
    {
      best = *begin;
    }
    return best;
  }
  const MaxGrid& finer = levels_[static_cast<size_t>(level - 1)];
  const int half = 1 << (level - 1);
  for (const Candidate* c = begin; c != end; ++c)
  {
    if (c->score <= best.score)
    {
      break;  // an upper bound no better than the best leaf: neither this block nor any later one can win
    }
    // The four children cover the block's quadrants, in the order (x, y), (x, y + h), (x + h, y), (x + h, y + h);
    // those starting beyond the window are not on the lattice.
    Candidate children[4];
    int count = 0;
    const size_t k = static_cast<size_t>(c->heading);
    if (c->dx + half <= lattice.max_x && c->dy + half <= lattice.max_y)
    {
      // All four: one pass over the points scores them together.
      const int up = half * stride_;
      const uint8_t* v = finer.data();
      const int offset = c->dy * stride_ + c->dx;
      int s00 = 0, s01 = 0, s10 = 0, s11 = 0;
      for (size_t i = cells.fast_begin[k]; i < cells.fast_begin[k + 1]; ++i)
      {
        const uint8_t* p = v + (cells.fast[i] + offset);
        s00 += p[0];
        s01 += p[up];
        s10 += p[half];
        s11 += p[up + half];
      }
      for (size_t i = cells.slow_begin[k]; i < cells.slow_begin[k + 1]; ++i)
      {
        const int x = cells.slow[i].x() + c->dx, y = cells.slow[i].y() + c->dy;
        s00 += valueAt(finer, x, y);
        s01 += valueAt(finer, x, y + half);
        s10 += valueAt(finer, x + half, y);
        s11 += valueAt(finer, x + half, y + half);
      }
      children[0] = {c->heading, c->dx, c->dy, s00};
      children[1] = {c->heading, c->dx, c->dy + half, s01};
      children[2] = {c->heading, c->dx + half, c->dy, s10};
      children[3] = {c->heading, c->dx + half, c->dy + half, s11};
      count = 4;
    }
    else
    {
      for (int i = 0; i < 2; ++i)
      {
        const int dx = c->dx + i * half;
        if (dx > lattice.max_x)
        {
          break;
        }
        for (int j = 0; j < 2; ++j)
        {
          const int dy = c->dy + j * half;
          if (dy > lattice.max_y)
          {
            break;
          }
          children[count++] = {c->heading, dx, dy, scoreCells(finer, cells, k, dx, dy)};
        }
      }
    }
    scored += count;
    // Best first; equal scores keep their order (a stable insertion sort of at most four).
    for (int i = 1; i < count; ++i)
    {
      const Candidate x = children[i];
      int j = i;
      for (; j > 0 && children[j - 1].score < x.score; --j)
      {
        children[j] = children[j - 1];
      }
      children[j] = x;
    }
    const Candidate r = branchAndBound(lattice, cells, children, children + count, level - 1, best.score, scored);
    if (r.heading >= 0 && r.score > best.score)
    {
      best = r;
    }
  }
  return best;
}
}  // namespace slam
}  // namespace alandr
