// Shape descriptors of parts and the matching of target parts to example parts (METHOD.md 2).
#pragma once

#include <cstdint>
#include <vector>

#include "types.h"

namespace light_transfer {

/// Invariant to position, rotation and uniform scale.
struct PartDescriptor {
  /// D2 shape distribution histogram (sums to 1) of pair distances / mean pair distance over
  /// [0, kD2Range) (Osada et al. 2002 normalise by the mean, which is robust to outliers; the
  /// last bin also holds the tail).
  VectorXd d2;
  /// PCA extent ratios (sigma2/sigma1, sigma3/sigma1): ratios of the standard deviations of the
  /// surface along its principal axes (lambda2/lambda1 with lambda the extents), in [0, 1].
  Eigen::Vector2d pca;
  /// Area-weighted histogram (sums to 1) of SDF / mean pair distance over [0, kSdfRange), or empty
  /// when no SDF was given (the SDF term is then left out of descriptor_distance).
  VectorXd sdf;
  double area = 0.0;       ///< surface area, world units squared (not part of the distance).
  double mean_pair = 0.0;  ///< mean pair distance of the surface, world units (the scale).
};

/// Upper end of the D2 histogram, in mean pair distances.
constexpr double kD2Range = 3.0;
/// Upper end of the SDF histogram, in mean pair distances.
constexpr double kSdfRange = 1.0;

struct DescriptorParameters {
  /// Independent point pairs for D2. [64, 1e6]  16,384 (65,536 until session 5): a quarter of
  /// the sampling, and bench_quality / bench_facades give the same lights to the bit.
  int d2_samples = 16384;
  int d2_bins = 32;        ///< [4, 256]
  int sdf_bins = 16;       ///< [4, 256]
  std::uint64_t seed = 0;  ///< seeds the area-weighted surface sampling (mt19937_64).
};

/// Weights of the descriptor distance terms (see descriptor_distance).  D2 (overall shape) and
/// PCA ratios (proportions) count fully; the SDF term (thickness relative to size) counts half,
/// because it adds the most under the one-axis stretches that matching must tolerate (with it,
/// the largest 2x-stretch distance grew from 0.97 to 1.30 on the parts measured below), and it
/// carries the noise of CGAL's ray sampling.
struct DescriptorWeights {
  double d2 = 1.0;   ///< weight of the D2 term (half the L1 distance, in [0, 1]).
  double pca = 1.0;  ///< weight of the PCA term (L1 distance of the two ratios, in [0, 2]).
  double sdf = 0.5;  ///< weight of the SDF term (chi-squared distance, in [0, 1]).
};

/// Descriptor of one part.
/// @param[in] part  a triangle mesh with at least one face of non-zero area, finite coordinates.
/// @param[in] sdf   #F SDF per face (world units), or empty to leave the SDF histogram out.
/// @throws std::invalid_argument "part descriptor: ..." for an empty or zero-area mesh, non-finite
///         coordinates, an SDF of the wrong size or parameters out of range.
PartDescriptor describe_part(const TriangleMesh& part, const VectorXd& sdf,
                             const DescriptorParameters& params = {});

/// Weighted sum of the distance terms between two descriptors; 0 for identical parts:
///   w.d2 * 0.5 * L1(d2) + w.pca * L1(pca) + w.sdf * chi2(sdf),
/// chi2(a, b) = 0.5 * sum (a - b)^2 / (a + b).  The SDF term is left out unless both descriptors
/// have an SDF histogram of the same size.
/// @throws std::invalid_argument when the D2 histograms differ in size.
double descriptor_distance(const PartDescriptor& a, const PartDescriptor& b,
                           const DescriptorWeights& weights = {});

/// Default max_distance of match_parts, measured with the default weights on 18 real parts (CGAL
/// sample meshes, Kenney castle / graveyard / city pieces) with the SDF the pipeline computes:
/// rotated, scaled, translated, re-triangulated copies lie within 0.03 of their original (0.026;
/// 0.019 with 65,536 D2 pairs)
/// (tests/cpp/test_part_descriptor.cpp); copies stretched along one axis (targets of other
/// heights and spans, which must still match) lie up to 1.30 away at 2x (90th percentile 0.99)
/// and 1.68 at 3x (90th percentile 1.50); distinct parts lie 0.26 to over 2 apart (10th
/// percentile 0.52, median 1.06, 90th percentile 1.73).  Stretch and shape differences overlap,
/// so no threshold separates them.  1.2 accepts 90 % of the 2x stretches and rejects what a user
/// sees as wrong: on blend_samples/lampposts.blend the small base and cap discs of the targets lie
/// 1.25 to 1.46 from the lit lamp head and from the unlit pole, and 1.5 lit them.  Scenes whose
/// targets are stretched further than 2x (a street of buildings of many heights) raise it.
constexpr double kDefaultMaxMatchDistance = 1.2;

/// For each target descriptor the index of the nearest example descriptor (lowest index on ties),
/// or -1 when that distance exceeds max_distance.
/// @param[out] distances  #targets distance to the nearest example (also for -1).
/// @throws std::invalid_argument for no examples, or max_distance negative or NaN.
VectorXi match_parts(const std::vector<PartDescriptor>& examples,
                     const std::vector<PartDescriptor>& targets, double max_distance,
                     VectorXd* distances = nullptr, const DescriptorWeights& weights = {});

}  // namespace light_transfer
