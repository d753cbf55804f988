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

CorrelativeMatcher::CorrelativeMatcher(const grid::OccupancyGrid& grid, const CorrelativeMatcherParams& params)
    : params_(params)
{
  params_.validate();
  unknown_value_ = quantize(params_.unknown_probability);
  Eigen::Vector2i first;
  limits_ = knownPart(grid, first);
  const int sx = limits_.sizeX(), sy = limits_.sizeY();

  // Level 0: the map itself, quantised.
  levels_.resize(static_cast<size_t>(params_.branch_and_bound_depth));
  MaxGrid& base = levels_[0];
  base.width = 1;
  base.size_x = sx;
  base.size_y = sy;
  base.values.resize(static_cast<size_t>(sx) * static_cast<size_t>(sy));
  for (int y = 0; y < sy; ++y)
  {
    for (int x = 0; x < sx; ++x)
    {
      const int gx = x + first.x(), gy = y + first.y();
      base.values[static_cast<size_t>(y) * sx + x] =
          grid.isKnown(gx, gy) ? quantize(grid.probability(gx, gy)) : unknown_value_;
    }
  }

  // Level h from level h-1 (width w = 2 wp): the maximum over [x, x + w) is the larger of those over [x, x + wp) and
  // [x + wp, x + w), along x for every row of level h-1, then along y for every column of that. A window of level
  // h-1 that starts outside its stored range lies wholly off the map and holds the unknown value. Each pass is an
  // element-wise maximum of two byte rows (maxOfRows).
  std::vector<uint8_t> line, rows;
  for (size_t h = 1; h < levels_.size(); ++h)
  {
    const MaxGrid& prev = levels_[h - 1];
    MaxGrid& g = levels_[h];
    const int wp = prev.width;
    g.width = 2 * wp;
    g.size_x = sx + g.width - 1;
    g.size_y = sy + g.width - 1;
    // Along x: line[j] is level h-1 at x = j - (w - 1), padded with the unknown value on both sides.
    line.assign(static_cast<size_t>(g.size_x + wp), unknown_value_);
    rows.resize(static_cast<size_t>(g.size_x) * prev.size_y);
    for (int y = 0; y < prev.size_y; ++y)
    {
      std::copy_n(prev.values.data() + static_cast<size_t>(y) * prev.size_x, prev.size_x, line.data() + wp);
      maxOfRows(line.data(), line.data() + wp, rows.data() + static_cast<size_t>(y) * g.size_x, g.size_x);
    }
    // Along y: output row y (index y + w - 1) from rows y and y + wp of 'rows' (index y + wp - 1, y + 2 wp - 1).
    g.values.resize(static_cast<size_t>(g.size_x) * g.size_y);
    const std::vector<uint8_t> unknown_row(static_cast<size_t>(g.size_x), unknown_value_);
    auto row = [&](int index)
    {
      return index >= 0 && index < prev.size_y ? rows.data() + static_cast<size_t>(index) * g.size_x
                                               : unknown_row.data();
    };
    for (int k = 0; k < g.size_y; ++k)
    {
      // k = y + w - 1; rows' index of y is y + wp - 1 = k - wp.
      maxOfRows(row(k - wp), row(k), g.values.data() + static_cast<size_t>(k) * g.size_x, g.size_x);
    }
  }
}

size_t CorrelativeMatcher::memoryBytes() const
{
  size_t bytes = 0;
  for (const MaxGrid& g : levels_)
  {
    bytes += g.values.size();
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

int CorrelativeMatcher::scoreCells(const MaxGrid& level, const Eigen::Vector2i* cells, size_t n_points, int dx,
                                   int dy) const
{
  const int pad = level.width - 1;
  const int ox = dx + pad, oy = dy + pad;
  int sum = 0;
  for (size_t k = 0; k < n_points; ++k)
  {
    const int x = cells[k].x() + ox, y = cells[k].y() + oy;
    // One unsigned comparison per axis tests 0 <= x < size_x.
    if (static_cast<unsigned>(x) < static_cast<unsigned>(level.size_x) &&
        static_cast<unsigned>(y) < static_cast<unsigned>(level.size_y))
    {
      sum += level.values[static_cast<size_t>(y) * level.size_x + x];
    }
    else
    {
      sum += unknown_value_;
    }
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
    sum += scoreCells(base, &cell, 1, 0, 0);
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
  // what makes one-cell translation steps exact and cheap.
  std::vector<Eigen::Vector2i> cells(lattice.headings.size() * n_points);
  const double inv_res = 1.0 / limits_.resolution();
  for (size_t k = 0; k < lattice.headings.size(); ++k)
  {
    const double c = std::cos(lattice.headings[k]), s = std::sin(lattice.headings[k]);
    for (size_t i = 0; i < n_points; ++i)
    {
      const Eigen::Vector2d& p = points[i];
      cells[k * n_points + i] = cellOf(limits_.origin(), inv_res, lattice.translation.x() + c * p.x() - s * p.y(),
                                       lattice.translation.y() + s * p.x() + c * p.y());
    }
  }

  // Step 3: the coarsest level's blocks, every 2^(depth-1) offsets from the window's lower-left corner, best first
  // (stable: equal bounds keep the lattice order, so the result does not depend on the sort's implementation).
  const int top = static_cast<int>(levels_.size()) - 1;
  const MaxGrid& coarsest = levels_[static_cast<size_t>(top)];
  std::vector<Candidate> candidates;
  for (size_t k = 0; k < lattice.headings.size(); ++k)
  {
    for (int dx = lattice.min_x; dx <= lattice.max_x; dx += coarsest.width)
    {
      for (int dy = lattice.min_y; dy <= lattice.max_y; dy += coarsest.width)
      {
        candidates.push_back(
            {static_cast<int>(k), dx, dy, scoreCells(coarsest, cells.data() + k * n_points, n_points, dx, dy)});
      }
    }
  }
  result.candidates_scored = static_cast<long>(candidates.size());
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.score > b.score; });

  // Step 4. A leaf must reach min_sum, i.e. exceed min_sum - 1.
  const long denominator = static_cast<long>(VALUE_MAX) * static_cast<long>(n_points);
  const int min_sum = minimumSum(params_.min_score, denominator);
  const Candidate best =
      branchAndBound(lattice, cells, n_points, candidates.data(), candidates.data() + candidates.size(), top,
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

CorrelativeMatcher::Candidate CorrelativeMatcher::branchAndBound(const Lattice& lattice,
                                                                 const std::vector<Eigen::Vector2i>& cells,
                                                                 size_t n_points, const Candidate* begin,
                                                                 const Candidate* end, int level, int threshold,
                                                                 long& scored) const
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
  const int half = finer.width;
  for (const Candidate* c = begin; c != end; ++c)
  {
    if (c->score <= best.score)
    {
      break;  // an upper bound no better than the best leaf: neither this block nor any later one can win
    }
    // The four children cover the block's quadrants; those starting beyond the window are not on the lattice.
    Candidate children[4];
    int count = 0;
    const Eigen::Vector2i* heading_cells = cells.data() + static_cast<size_t>(c->heading) * n_points;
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
        children[count++] = {c->heading, dx, dy, scoreCells(finer, heading_cells, n_points, dx, dy)};
      }
    }
    scored += count;
    std::stable_sort(children, children + count,
                     [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
    const Candidate r =
        branchAndBound(lattice, cells, n_points, children, children + count, level - 1, best.score, scored);
    if (r.heading >= 0 && r.score > best.score)
    {
      best = r;
    }
  }
  return best;
}
}  // namespace slam
}  // namespace alandr
