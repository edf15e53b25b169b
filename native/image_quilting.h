// Efros–Freeman image quilting of float images with validity masks and a label channel.
//
// Independent of voxels: the patch-synthesis transfer (patch_synthesis.h) paints light textures
// into these images, but the algorithm works on any masked float image and is unit-tested alone.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "progress.h"

namespace light_transfer {

/// Row-major float image (texel values), rows x cols.
using ImageF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// Row-major byte mask (1 = valid texel, 0 = outside the surface), rows x cols.
using MaskU8 = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// Row-major integer label image (e.g. the source light index; -1 = none), rows x cols.
using LabelI = Eigen::Matrix<std::int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// An image with a validity mask and a label channel carried along with the values.
struct MaskedImage {
  ImageF value;  ///< texel values (any finite floats; light textures use [0, 1]).
  MaskU8 valid;  ///< same shape as value.
  LabelI label;  ///< same shape as value; copied with the values by quilting.

  int rows() const { return static_cast<int>(value.rows()); }
  int cols() const { return static_cast<int>(value.cols()); }
};

struct QuiltParameters {
  int block_size = 16;     ///< B in texels, [2, 1024]; clamped per axis to the source size.
  int overlap = 3;         ///< overlap in texels, [1, B/2]; clamped to B - 1.
  double tolerance = 0.1;  ///< candidates within (1 + tolerance) x best error. [0, 10]
  std::uint64_t seed = 0;  ///< seeds std::mt19937_64 for the candidate choice.
  /// Preferred source position of a block = its canvas position + (align_row, align_col).
  /// Along an axis where that preferred position is a possible source position, each candidate
  /// pays align_weight x (deviation in texels)^2 on top of its overlap error, so an example
  /// quilted onto a canvas of its own size reproduces itself instead of a shifted copy.
  int align_row = 0;
  int align_col = 0;
  double align_weight = 0.0;  ///< [0, inf); 0 = plain Efros–Freeman quilting.
  /// > 0: the preferred source column is taken modulo this period (a cylinder unwrap's width).
  int align_col_period = 0;
  /// Cost per canvas-valid texel of a block that a candidate would fill from an invalid source
  /// texel (a hole); < 0 = automatic (2 x the mean squared value of the valid source texels).
  double coverage_weight = -1.0;
  /// The canvas is periodic in columns (a cylinder unwrap: column cols is column 0).  Each row's
  /// blocks then go on past the last column until the last one overlaps the row's first block by
  /// at least the overlap; its texels past the last column wrap to column 0 onwards, its error
  /// counts the texels it overlaps there, and a third minimum-error cut joins it to the first
  /// block.  Ignored when the canvas is narrower than two block steps.
  bool wrap_cols = false;
  /// The source is periodic in columns too: candidate blocks may cross its last column into its
  /// first, and the alignment deviation in columns is measured around the period.
  bool wrap_source_cols = false;
  /// Scores only the candidates that can be chosen: in order of growing alignment cost, a
  /// candidate whose hole and alignment costs alone pass (1 + tolerance) x the best error found
  /// so far (plus the limit's 1e-9 slack) is left out.  Exact: the blocks, the result and the
  /// random draws are those of scoring every candidate (false, kept for tests and as the plain
  /// definition).
  bool prune = true;
};

/// One placed block: canvas top-left corner, source top-left corner, and its error.
struct QuiltBlock {
  int row = 0, col = 0;  ///< canvas position (top-left texel; col + B may pass cols if wrapped).
  int source_row = 0, source_col = 0;  ///< source position (top-left texel).
  double error = 0.0;                  ///< masked overlap SSD + coverage + alignment costs.
};

struct QuiltResult {
  MaskedImage image;               ///< canvas-sized; value 0 and label -1 on invalid texels.
  std::vector<QuiltBlock> blocks;  ///< in placement (raster) order.
  std::int64_t scored = 0;         ///< candidate errors computed over all blocks (see prune).
};

/// Synthesises a canvas of the size and validity mask `canvas_valid` from `source` by image
/// quilting (Efros & Freeman 2001): blocks in raster order with a step of B - overlap; each block
/// is chosen at random (seeded) among the source positions whose error is within
/// (1 + tolerance) x the best, where the error is the SSD over the already-filled canvas texels of
/// the block that are valid in both images (masked SSD), plus the hole and alignment costs of
/// QuiltParameters; then joined along minimum-error boundary cuts (dynamic programming) through
/// the left and top overlaps.  A block clipped by the canvas edge is matched against source blocks
/// of its clipped size (so it may come from the source's edge).  The candidate errors are computed
/// in parallel (TBB) but the result depends only on the inputs and the seed.  With wrap_cols the
/// canvas is a cylinder: no seam is left where its last column meets its first (see
/// QuiltParameters::wrap_cols).
/// @param[in] source        source image; its label channel is carried into the result.
/// @param[in] canvas_valid  rows x cols mask of the canvas (both >= 1).
/// @param[in] progress      called from any one thread at a time, at most every 50 ms, while the
///                          candidates are scored: a cancel stops within about that.
/// @throws std::invalid_argument "quilt: ..." for empty or mis-shaped images, a source or canvas
///         of more than kMaxQuiltTexels (run_budgets.h, ~10 bytes per texel), non-finite values,
///         a source without valid texels, or parameters out of range; Cancelled on request.
QuiltResult quilt_image(const MaskedImage& source, const MaskU8& canvas_valid,
                        const QuiltParameters& params = {}, const ProgressCallback& progress = {});

/// Minimum-error boundary cut through an overlap: the top-to-bottom path, one column per row,
/// moving at most one column between consecutive rows, with the smallest sum of `cost` along it
/// (dynamic programming; ties go to the smaller column).  Returns the path's column per row.
/// @param[in] cost  rows x cols, rows >= 1, cols >= 1, finite.
/// @throws std::invalid_argument for an empty or non-finite cost.
std::vector<int> min_error_boundary_cut(const Eigen::MatrixXd& cost);

}  // namespace light_transfer
