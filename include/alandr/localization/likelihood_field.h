// SPDX-License-Identifier: BSD-3-Clause
// Likelihood-field range sensor model, Prob. Robotics ch. 6.4 (Table 6.3), as ROS amcl implements it.
//
// Steps: (1) at construction, the Euclidean distance from every cell centre to the nearest occupied cell centre is
// computed with cv::distanceTransform (exact, DIST_MASK_PRECISE) and clipped at max_dist. Unlike amcl, the inside of
// a solid obstacle is not a zero-distance plateau: an occupied cell's distance is that to the obstacle's surface
// cells (those touching a non-occupied cell), so endpoints pushed deep into a thick wall are penalised too (a second
// distance transform; no change for the one- or two-cell walls of a SLAM map); (2) from it a per-cell table of
// beam scores is precomputed, p_z = z_hit * exp(-d^2 / (2 sigma_hit^2)) + z_rand / max_range, so that a beam costs one
// transform and a bilinear lookup between the four surrounding cell centres (with interpolate off, amcl's lookup of
// the endpoint's cell); (3) a scan's endpoints (in base_link) are moved by the particle's pose into the map and their
// scores combined. Endpoints off the map count as d = max_dist. Two combinations, amcl's laser_model_type:
//  - LIKELIHOOD_FIELD (amcl "likelihood_field"): weight = 1 + sum p_z^3 (amcl's ad-hoc, deliberately flat mix);
//  - LIKELIHOOD_FIELD_PROB (amcl "likelihood_field_prob"): weight = prod p_z, the book's product.
// scanLogWeight() returns the logarithm of the weight in both cases, so products never underflow.
#ifndef ALANDR_LOCALIZATION_LIKELIHOOD_FIELD_H
#define ALANDR_LOCALIZATION_LIKELIHOOD_FIELD_H

#include <string>
#include <vector>

#include <Eigen/Core>

#include "alandr/common/pose2d.h"
#include "alandr/maps/occupancy_map.h"

namespace alandr
{
namespace localization
{
enum class LaserModelType
{
  LIKELIHOOD_FIELD,
  LIKELIHOOD_FIELD_PROB
};

/// Parses amcl's laser_model_type names "likelihood_field" and "likelihood_field_prob". Throws std::invalid_argument
/// naming the value otherwise (amcl's "beam" model is not implemented).
LaserModelType parseLaserModelType(const std::string& name);

struct LikelihoodFieldParams
{
  LaserModelType type = LaserModelType::LIKELIHOOD_FIELD;
  double z_hit = 0.95;      ///< weight of the Gaussian hit term (amcl laser_z_hit)
  double z_rand = 0.05;     ///< weight of the uniform random term (amcl laser_z_rand)
  double sigma_hit = 0.2;   ///< m, std dev of the hit term (amcl laser_sigma_hit)
  double max_dist = 2.0;    ///< m, distances are clipped here (amcl laser_likelihood_max_dist)
  double max_range = 30.0;  ///< m, the uniform term's range: z_rand / max_range (the laser's range_max)
  /// Bilinear interpolation of the per-cell scores between cell centres (amcl: the endpoint's cell only). It removes
  /// the half-cell staircase of the field, which otherwise biases the pose by up to half a cell.
  bool interpolate = true;
};

class LikelihoodField
{
public:
  /// Builds the distance field of `map` (cells > 50 are occupied; -1 and <= 50 are not). Throws std::invalid_argument
  /// on an empty or inconsistent map or non-positive parameters.
  LikelihoodField(const maps::OccupancyMap& map, const LikelihoodFieldParams& params);

  /// Distance (m) from the centre of the cell holding map-frame point p to the nearest occupied cell centre (for a free
  /// or unknown cell) or to the nearest surface cell centre of its obstacle (for an occupied cell: its distance to the
  /// nearest non-occupied cell centre minus one cell), clipped at max_dist; max_dist off the map.
  double distance(const Eigen::Vector2d& p_map) const;

  /// p_z of a beam whose endpoint lies `distance_m` from the nearest obstacle.
  double beamProbability(double distance_m) const;

  /// Log of the weight of endpoints given in base_link for the base at `pose_in_map` (see the file comment).
  double scanLogWeight(const Pose2D& pose_in_map, const std::vector<Eigen::Vector2d>& endpoints_base) const;

  const LikelihoodFieldParams& params() const
  {
    return params_;
  }
  const maps::OccupancyMap& map() const
  {
    return map_;
  }

private:
  maps::OccupancyMap map_;
  LikelihoodFieldParams params_;
  Pose2D grid_from_map_;  // inverse(map origin): map frame -> grid frame (cell (0,0) corner at 0, axes along cells)
  double inv_resolution_ = 0.0;
  std::vector<float> distance_;  // m, per cell, clipped
  std::vector<float> score_;     // per cell: p_z^3 (LIKELIHOOD_FIELD) or log p_z (LIKELIHOOD_FIELD_PROB), padded
  int padded_width_ = 0;         // map width + 2: the table has a one-cell off-map border
  float off_map_score_ = 0.0f;
};
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_LIKELIHOOD_FIELD_H
