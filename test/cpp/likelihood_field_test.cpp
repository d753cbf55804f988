// SPDX-License-Identifier: BSD-3-Clause
// Likelihood field against brute force: distances from every cell centre to the nearest occupied cell centre, and scan
// weights computed beam by beam from those distances, on seeded random maps (also with a rotated map origin).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "alandr/localization/likelihood_field.h"

namespace
{
using alandr::Pose2D;
using alandr::localization::LaserModelType;
using alandr::localization::LikelihoodField;
using alandr::localization::LikelihoodFieldParams;
using alandr::maps::OccupancyMap;

OccupancyMap randomMap(int w, int h, double res, const Pose2D& origin, double occupied_fraction, std::mt19937& rng)
{
  OccupancyMap map;
  map.width = w;
  map.height = h;
  map.resolution = res;
  map.origin = origin;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < w * h; ++i)
  {
    const double r = u(rng);
    map.data.push_back(r < occupied_fraction ? 100 : (r < 0.5 ? 0 : (r < 0.6 ? 50 : -1)));
  }
  return map;
}

/// Brute force: distance from the centre of the cell holding p to the nearest occupied cell centre, or, inside an
/// obstacle, to the nearest non-occupied cell centre minus one cell; clipped.
double bruteDistance(const OccupancyMap& map, const Eigen::Vector2d& p, double max_dist)
{
  int cx, cy;
  map.worldToCell(p, cx, cy);
  if (!map.contains(cx, cy))
  {
    return max_dist;
  }
  const bool inside = map.at(cx, cy) > 50;
  double best = std::numeric_limits<double>::infinity();
  for (int y = 0; y < map.height; ++y)
  {
    for (int x = 0; x < map.width; ++x)
    {
      if ((map.at(x, y) > 50) != inside)
      {
        best = std::min(best, std::hypot(x - cx, y - cy));
      }
    }
  }
  if (!std::isfinite(best))  // all cells occupied, or none
  {
    return inside ? 0.0 : max_dist;
  }
  return std::min(max_dist, map.resolution * (inside ? best - 1.0 : best));
}

double brutePz(const LikelihoodFieldParams& p, double d)
{
  return p.z_hit * std::exp(-d * d / (2 * p.sigma_hit * p.sigma_hit)) + p.z_rand / p.max_range;
}

/// Brute force beam score: p_z^3 or log p_z of the cell (cx, cy) (off the map: of max_dist).
double bruteScore(const OccupancyMap& map, const LikelihoodFieldParams& p, int cx, int cy)
{
  const double d = map.contains(cx, cy) ? bruteDistance(map, map.cellCenter(cx, cy), p.max_dist) : p.max_dist;
  const double pz = brutePz(p, d);
  return p.type == LaserModelType::LIKELIHOOD_FIELD ? pz * pz * pz : std::log(pz);
}

/// Brute force score of a map point: its cell's (nearest) or bilinear between the four surrounding cell centres.
double bruteScoreAt(const OccupancyMap& map, const LikelihoodFieldParams& p, const Eigen::Vector2d& point)
{
  const Eigen::Vector2d g = alandr::transformPoint(inverse(map.origin), point) / map.resolution;
  if (!p.interpolate)
  {
    int cx, cy;
    map.worldToCell(point, cx, cy);
    return bruteScore(map, p, cx, cy);
  }
  if (g.x() < -0.5 || g.y() < -0.5 || g.x() >= map.width + 0.5 || g.y() >= map.height + 0.5)
  {
    return bruteScore(map, p, -5, -5);
  }
  const int i = static_cast<int>(std::floor(g.x() - 0.5)), j = static_cast<int>(std::floor(g.y() - 0.5));
  const double fx = g.x() - 0.5 - i, fy = g.y() - 0.5 - j;
  return (1 - fx) * (1 - fy) * bruteScore(map, p, i, j) + fx * (1 - fy) * bruteScore(map, p, i + 1, j) +
         (1 - fx) * fy * bruteScore(map, p, i, j + 1) + fx * fy * bruteScore(map, p, i + 1, j + 1);
}
}  // namespace

TEST(LikelihoodField, DistancesMatchBruteForce)
{
  std::mt19937 rng(42);
  const std::vector<Pose2D> origins = {Pose2D(0, 0, 0), Pose2D(-1.3, 2.1, 0.0), Pose2D(0.7, -0.4, 0.4)};
  for (const Pose2D& origin : origins)
  {
    for (double fraction : {0.002, 0.03, 0.2})
    {
      const OccupancyMap map = randomMap(37, 29, 0.1, origin, fraction, rng);
      LikelihoodFieldParams params;
      params.max_dist = 1.5;
      const LikelihoodField field(map, params);
      for (int cy = 0; cy < map.height; ++cy)
      {
        for (int cx = 0; cx < map.width; ++cx)
        {
          const Eigen::Vector2d c = map.cellCenter(cx, cy);
          ASSERT_NEAR(field.distance(c), bruteDistance(map, c, params.max_dist), 1e-5)
              << "cell " << cx << "," << cy << " fraction " << fraction << " origin yaw " << origin.theta;
        }
      }
    }
  }
}

TEST(LikelihoodField, OffTheMapAndEmptyMapsGiveMaxDistance)
{
  std::mt19937 rng(1);
  OccupancyMap map = randomMap(10, 10, 0.05, Pose2D(0, 0, 0), 0.1, rng);
  LikelihoodFieldParams params;
  params.max_dist = 0.8;
  const LikelihoodField field(map, params);
  EXPECT_DOUBLE_EQ(field.distance(Eigen::Vector2d(-0.01, 0.2)), 0.8);
  EXPECT_DOUBLE_EQ(field.distance(Eigen::Vector2d(0.2, 0.5)), 0.8);  // y = 0.5 is the top border, off the map
  EXPECT_DOUBLE_EQ(field.distance(Eigen::Vector2d(std::nan(""), 0.2)), 0.8);
  for (int8_t& v : map.data)
  {
    v = v > 50 ? 0 : v;
  }
  const LikelihoodField empty(map, params);
  EXPECT_NEAR(empty.distance(map.cellCenter(4, 4)), 0.8, 1e-6);  // stored as float
}

TEST(LikelihoodField, ScanWeightsMatchBruteForceForBothModelsAndLookups)
{
  std::mt19937 rng(42);
  const OccupancyMap map = randomMap(60, 50, 0.1, Pose2D(-2.0, -1.0, 0.3), 0.02, rng);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (LaserModelType type : {LaserModelType::LIKELIHOOD_FIELD, LaserModelType::LIKELIHOOD_FIELD_PROB})
  {
    for (bool interpolate : {false, true})
    {
      LikelihoodFieldParams params;
      params.type = type;
      params.interpolate = interpolate;
      params.z_hit = 0.8;
      params.z_rand = 0.2;
      params.sigma_hit = 0.15;
      params.max_dist = 1.0;
      params.max_range = 8.0;
      const LikelihoodField field(map, params);
      for (int trial = 0; trial < 100; ++trial)
      {
        const Pose2D pose(1.5 + 2 * u(rng), 2.5 + 2 * u(rng), 3.14 * u(rng));
        std::vector<Eigen::Vector2d> endpoints;
        for (int b = 0; b < 30; ++b)
        {
          endpoints.emplace_back(4 * u(rng), 4 * u(rng));  // some land off the map
        }
        double sum = 0.0;
        for (const Eigen::Vector2d& e : endpoints)
        {
          sum += bruteScoreAt(map, params, alandr::transformPoint(pose, e));
        }
        const double expected = type == LaserModelType::LIKELIHOOD_FIELD ? std::log(1.0 + sum) : sum;
        ASSERT_NEAR(field.scanLogWeight(pose, endpoints), expected, 1e-4 * (1.0 + std::abs(expected)))
            << "trial " << trial << " interpolate " << interpolate;
      }
    }
  }
}

TEST(LikelihoodField, InterpolationIsContinuousAndExactAtCellCentres)
{
  std::mt19937 rng(3);
  const OccupancyMap map = randomMap(20, 20, 0.05, Pose2D(0, 0, 0), 0.05, rng);
  LikelihoodFieldParams params;
  params.type = LaserModelType::LIKELIHOOD_FIELD_PROB;
  const LikelihoodField field(map, params);
  const std::vector<Eigen::Vector2d> origin_point = {Eigen::Vector2d(0, 0)};
  for (int cy = 0; cy < 20; ++cy)
  {
    for (int cx = 0; cx < 20; ++cx)
    {
      const Eigen::Vector2d c = map.cellCenter(cx, cy);
      EXPECT_NEAR(field.scanLogWeight(Pose2D(c.x(), c.y(), 0), origin_point),
                  std::log(field.beamProbability(field.distance(c))), 1e-5);
    }
  }
  // Crossing a cell border moves the score by a small step only.
  double previous = field.scanLogWeight(Pose2D(0.3, 0.52, 0), origin_point);
  for (double x = 0.3; x < 0.7; x += 0.001)
  {
    const double now = field.scanLogWeight(Pose2D(x, 0.52, 0), origin_point);
    EXPECT_LT(std::abs(now - previous), 0.05) << x;
    previous = now;
  }
}

TEST(LikelihoodField, TruePoseScoresBestInARoom)
{
  // A 4 m x 3 m room (walls one cell thick) with a pillar; endpoints are points on the walls seen from the true pose.
  OccupancyMap map;
  map.width = 80;
  map.height = 60;
  map.resolution = 0.05;
  map.data.assign(80 * 60, 0);
  for (int x = 0; x < 80; ++x)
  {
    map.data[x] = map.data[59 * 80 + x] = 100;
  }
  for (int y = 0; y < 60; ++y)
  {
    map.data[y * 80] = map.data[y * 80 + 79] = 100;
  }
  for (int y = 20; y < 26; ++y)
  {
    for (int x = 50; x < 56; ++x)
    {
      map.data[y * 80 + x] = 100;
    }
  }
  LikelihoodFieldParams params;
  params.type = LaserModelType::LIKELIHOOD_FIELD_PROB;
  params.sigma_hit = 0.1;
  const LikelihoodField field(map, params);
  const Pose2D truth(1.2, 1.1, 0.4);
  std::vector<Eigen::Vector2d> endpoints;
  for (int cy = 0; cy < map.height; cy += 3)
  {
    for (int cx = 0; cx < map.width; cx += 3)
    {
      if (map.at(cx, cy) == 100)
      {
        endpoints.push_back(alandr::transformPoint(inverse(truth), map.cellCenter(cx, cy)));
      }
    }
  }
  const double best = field.scanLogWeight(truth, endpoints);
  for (const Pose2D& d : {Pose2D(0.1, 0, 0), Pose2D(0, -0.1, 0), Pose2D(0, 0, 0.05), Pose2D(-0.2, 0.1, -0.1)})
  {
    EXPECT_LT(field.scanLogWeight(compose(truth, d), endpoints), best) << d.x << " " << d.y << " " << d.theta;
  }
}

TEST(LikelihoodField, RejectsBadInput)
{
  OccupancyMap map;
  LikelihoodFieldParams params;
  EXPECT_THROW(LikelihoodField(map, params), std::invalid_argument);
  map.width = map.height = 2;
  map.resolution = 0.05;
  map.data = {0, 0, 0, 0};
  params.sigma_hit = 0.0;
  EXPECT_THROW(LikelihoodField(map, params), std::invalid_argument);
  EXPECT_THROW(alandr::localization::parseLaserModelType("beam"), std::invalid_argument);
  EXPECT_EQ(alandr::localization::parseLaserModelType("likelihood_field_prob"), LaserModelType::LIKELIHOOD_FIELD_PROB);
}
