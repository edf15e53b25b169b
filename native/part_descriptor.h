// Shape descriptors of parts and the matching of target parts to example parts (METHOD.md 2).
#pragma once

#include <cstdint>
#include <vector>

#include "types.h"

namespace light_transfer {

/// Invariant to position, rotation and uniform scale.
struct PartDescriptor {
  VectorXd d2;          ///< D2 shape distribution histogram (sums to 1), distances / diameter.
  Eigen::Vector2d pca;  ///< PCA extent ratios (lambda2/lambda1, lambda3/lambda1).
  VectorXd sdf;         ///< area-weighted histogram of SDF / part diameter (sums to 1).
};

struct DescriptorParameters {
  int d2_samples = 4096;  ///< point pairs for D2. [64, 1e6]
  int d2_bins = 32;       ///< [4, 256]
  int sdf_bins = 16;      ///< [4, 256]
  std::uint64_t seed = 0; ///< seeds the surface sampling.
};

/// Descriptor of one part.
/// @param[in] sdf  #F SDF per face (world units), or empty to leave the SDF histogram uniform.
PartDescriptor describe_part(const TriangleMesh& part, const VectorXd& sdf,
                             const DescriptorParameters& params = {});

/// Weighted sum of the L1 / chi-squared terms between two descriptors; 0 for identical parts.
double descriptor_distance(const PartDescriptor& a, const PartDescriptor& b);

/// For each target descriptor the index of the nearest example descriptor, or -1 when the
/// distance exceeds max_distance.  @param[out] distances  #targets distance to the chosen one.
VectorXi match_parts(const std::vector<PartDescriptor>& examples,
                     const std::vector<PartDescriptor>& targets, double max_distance,
                     VectorXd* distances = nullptr);

}  // namespace light_transfer
