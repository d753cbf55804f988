// SPDX-License-Identifier: BSD-3-Clause
#include "alandr/localization/likelihood_field.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace alandr
{
namespace localization
{
LaserModelType parseLaserModelType(const std::string& name)
{
  if (name == "likelihood_field")
  {
    return LaserModelType::LIKELIHOOD_FIELD;
  }
  if (name == "likelihood_field_prob")
  {
    return LaserModelType::LIKELIHOOD_FIELD_PROB;
  }
  throw std::invalid_argument("laser_model_type: '" + name +
                              "' is not supported (use likelihood_field or likelihood_field_prob)");
}

LikelihoodField::LikelihoodField(const maps::OccupancyMap& map, const LikelihoodFieldParams& params)
    : map_(map), params_(params)
{
  if (map.width <= 0 || map.height <= 0 || map.data.size() != static_cast<size_t>(map.width) * map.height)
  {
    throw std::invalid_argument("likelihood field: empty or inconsistent map (" + std::to_string(map.width) + " x " +
                                std::to_string(map.height) + ", " + std::to_string(map.data.size()) + " cells)");
  }
  if (!(map.resolution > 0.0))
  {
    throw std::invalid_argument("likelihood field: map resolution must be > 0");
  }
  if (!(params.sigma_hit > 0.0) || !(params.max_dist > 0.0) || !(params.max_range > 0.0) || params.z_hit < 0.0 ||
      params.z_rand < 0.0 || !(params.z_hit + params.z_rand > 0.0))
  {
    throw std::invalid_argument(
        "likelihood field: need sigma_hit > 0, max_dist > 0, max_range > 0, z_hit >= 0, "
        "z_rand >= 0 and z_hit + z_rand > 0");
  }
  grid_from_map_ = inverse(map.origin);
  inv_resolution_ = 1.0 / map.resolution;

  // cv::distanceTransform measures the distance to the nearest zero pixel. Outside: occupied cells are the zeros.
  // Inside: the other cells are the zeros, so that an occupied cell's distance to the nearest surface cell (one with a
  // non-occupied neighbour) is its distance to the nearest non-occupied cell minus one cell.
  cv::Mat outside_mask(map.height, map.width, CV_8UC1);
  cv::Mat inside_mask(map.height, map.width, CV_8UC1);
  bool any_occupied = false, any_other = false;
  for (int cy = 0; cy < map.height; ++cy)
  {
    for (int cx = 0; cx < map.width; ++cx)
    {
      const bool occupied = map.at(cx, cy) > 50;
      any_occupied = any_occupied || occupied;
      any_other = any_other || !occupied;
      outside_mask.at<uint8_t>(cy, cx) = occupied ? 0 : 1;
      inside_mask.at<uint8_t>(cy, cx) = occupied ? 1 : 0;
    }
  }
  const size_t cells = map.data.size();
  distance_.assign(cells, static_cast<float>(params.max_dist));
  if (any_occupied)
  {
    cv::Mat outside, inside;
    cv::distanceTransform(outside_mask, outside, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    if (any_other)
    {
      cv::distanceTransform(inside_mask, inside, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    }
    for (int cy = 0; cy < map.height; ++cy)
    {
      const float* out_row = outside.ptr<float>(cy);
      const float* in_row = any_other ? inside.ptr<float>(cy) : nullptr;
      for (int cx = 0; cx < map.width; ++cx)
      {
        double d = out_row[cx];
        if (d == 0.0)
        {
          d = in_row ? in_row[cx] - 1.0 : 0.0;
        }
        distance_[static_cast<size_t>(cy) * map.width + cx] =
            static_cast<float>(std::min(d * map.resolution, params.max_dist));
      }
    }
  }
  // The score table has a one-cell border of off-map cells, so that the bilinear lookup needs no bounds checks.
  auto score_of = [this](double d)
  {
    const double pz = beamProbability(d);
    return static_cast<float>(params_.type == LaserModelType::LIKELIHOOD_FIELD ? pz * pz * pz : std::log(pz));
  };
  off_map_score_ = score_of(params.max_dist);
  padded_width_ = map.width + 2;
  score_.assign(static_cast<size_t>(padded_width_) * (map.height + 2), off_map_score_);
  for (int cy = 0; cy < map.height; ++cy)
  {
    for (int cx = 0; cx < map.width; ++cx)
    {
      score_[static_cast<size_t>(cy + 1) * padded_width_ + cx + 1] =
          score_of(distance_[static_cast<size_t>(cy) * map.width + cx]);
    }
  }
}

double LikelihoodField::beamProbability(double distance_m) const
{
  return params_.z_hit * std::exp(-distance_m * distance_m / (2.0 * params_.sigma_hit * params_.sigma_hit)) +
         params_.z_rand / params_.max_range;
}

double LikelihoodField::distance(const Eigen::Vector2d& p_map) const
{
  const Eigen::Vector2d g = transformPoint(grid_from_map_, p_map) * inv_resolution_;
  if (!(g.x() >= 0.0) || !(g.y() >= 0.0) || g.x() >= map_.width || g.y() >= map_.height)
  {
    return params_.max_dist;
  }
  return distance_[static_cast<size_t>(g.y()) * map_.width + static_cast<size_t>(g.x())];
}

double LikelihoodField::scanLogWeight(const Pose2D& pose_in_map, const std::vector<Eigen::Vector2d>& endpoints) const
{
  // One transform straight into cell units: T_grid_base = T_grid_map * T_map_base, scaled by 1 / resolution.
  const Pose2D t = compose(grid_from_map_, pose_in_map);
  const double c = std::cos(t.theta) * inv_resolution_, s = std::sin(t.theta) * inv_resolution_;
  const double tx = t.x * inv_resolution_, ty = t.y * inv_resolution_;
  const double w = map_.width, h = map_.height;
  const size_t stride = static_cast<size_t>(padded_width_);
  const float* score = score_.data();
  double sum = 0.0;
  if (params_.interpolate)
  {
    // Bilinear between the four cell centres around the endpoint. In padded cells, real cell cx has its centre at
    // cx + 1.5, so u = gx + 0.5 is the coordinate with the centres on whole numbers.
    for (const Eigen::Vector2d& p : endpoints)
    {
      const double u = tx + c * p.x() - s * p.y() + 0.5;
      const double v = ty + s * p.x() + c * p.y() + 0.5;
      // Written so that NaN falls off the map; truncation equals floor for non-negative values.
      if (u >= 0.0 && v >= 0.0 && u < w + 1.0 && v < h + 1.0)
      {
        const size_t i = static_cast<size_t>(u), j = static_cast<size_t>(v);
        const double fx = u - static_cast<double>(i), fy = v - static_cast<double>(j);
        const float* row = score + j * stride + i;
        const double bottom = row[0] + fx * (row[1] - row[0]);
        const double top = row[stride] + fx * (row[stride + 1] - row[stride]);
        sum += bottom + fy * (top - bottom);
      }
      else
      {
        sum += off_map_score_;
      }
    }
  }
  else
  {
    for (const Eigen::Vector2d& p : endpoints)
    {
      const double gx = tx + c * p.x() - s * p.y();
      const double gy = ty + s * p.x() + c * p.y();
      if (gx >= 0.0 && gy >= 0.0 && gx < w && gy < h)
      {
        sum += score[(static_cast<size_t>(gy) + 1) * stride + static_cast<size_t>(gx) + 1];
      }
      else
      {
        sum += off_map_score_;
      }
    }
  }
  return params_.type == LaserModelType::LIKELIHOOD_FIELD ? std::log1p(sum) : sum;
}
}  // namespace localization
}  // namespace alandr
