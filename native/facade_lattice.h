// Light lattices per facade region kind: learned on an example building, laid on a target's
// regions (METHOD.md 6b, facade synthesis).
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <vector>

#include "facade_regions.h"
#include "lights.h"
#include "types.h"
#include "voxel_shell.h"

namespace light_transfer {

/// Region kinds the lattices are learned for: walls by facing (four sectors of 90 degrees around
/// up, sector 0 centred on the normal of the example's largest wall, counted anticlockwise seen
/// from above), flat roofs (normal within acos(kFlatRoofCosine) of up), pitched roofs (tilted
/// more: gable, hipped, shed slopes), undersides.  Each kind is lit on a target only as the
/// example lights that kind: an example whose only lit roof is flat (a roof terrace's lamps)
/// leaves pitched roofs dark, and one with a lit pitched roof leaves flat roofs dark.
enum FacadeKey {
  kWallSector0 = 0,
  kRoofKey = 4,
  kUndersideKey = 5,
  kPitchedRoofKey = 6,
  kFacadeKeys = 7
};
/// A roof region is flat when its normal lies within 10 degrees of up.
inline constexpr double kFlatRoofCosine = 0.98480775301220806;
/// facade_model's self-check compares every laid light with every example light: up to this many.
inline constexpr int kSelfCheckLights = 2000;

/// One row of lights laid apart from a wall lattice's regular rows: a ground floor lit unlike the
/// floors above it (doors, a shop front), or a row under the wall's top edge (roof-edge lights).
struct FacadeRow {
  bool present = false;
  /// Ground row: its height above the building's base; top row: its depth below the region's top
  /// edge (world units).
  double offset = 0.0;
  /// Top row: the example's gap down to the next row (regular rows nearer than half of it to
  /// the top row give way); 0 when the top row is the only row.
  double gap = 0.0;
  double spacing_s = 0.0;                   ///< column spacing, world units; 0 = one column.
  double margin_s0 = 0.0, margin_s1 = 0.0;  ///< first / last column's distance from the s edges.
  bool edge = false;  ///< two columns, one at each edge's margin, whatever the width (corners).
  /// The margins differ from wall to wall in the example, so they are a lower bound: a region
  /// takes as many columns as fit at the spacing, centred, never one more packed closer.
  bool margin_bound = false;
  int slots_s = 1;  ///< lattice slots along s on the example's row with the most lights ...
  std::vector<char> mask = {1};  ///< ... and which are lit.
};

/// The light lattice of one region kind, in region coordinates: s along the region (walls: the
/// horizontal direction up x normal; roofs: the same on a pitched roof, else the largest wall's
/// s, on a target the s of its wall facing most nearly like the example's walls), t across it
/// (walls: up projected onto the wall; pitched roofs: upslope), both world units, measured from the
/// lower edges of the region's box; a wall's regular rows are measured from the building's base
/// instead (floors continue across setbacks), and a ground row and a top row that differ from them
/// (FacadeRow) are kept apart.
struct FacadeLattice {
  bool present = false;    ///< the example has a major region of this kind.
  bool lit = false;        ///< ... with at least one light on it.
  double spacing_s = 0.0;  ///< column spacing, world units; 0 = one column.
  double spacing_t = 0.0;  ///< row spacing, world units; 0 = one row.
  double margin_s0 = 0.0;  ///< first column's distance from the region's s edge.
  double margin_s1 = 0.0;  ///< last column's distance from the far s edge.
  double margin_t0 = 0.0;  ///< first row's distance from the region's bottom (t) edge.
  double margin_t1 = 0.0;  ///< last row's distance from the top edge.
  double fill = 1.0;       ///< lights / (rows x columns) on the example's regions (1 = full).
  int lights = 0;          ///< example lights on regions of this kind.
  double area = 0.0;       ///< example area of those regions, world units^2 (voxels x h^2 / 1.7).
  /// The smallest box area (world units^2) of a lit example region of this kind, and the
  /// smallest box width (s) and height (t) of one: a target region under a quarter of that area
  /// and under a quarter of that width or height (a cornice strip, a sill) gets no lights, while
  /// a narrow facet as tall as the lit walls (an octagon's, a chamfered corner's) does.
  double min_lit_area = 0.0;
  double min_lit_s = 0.0, min_lit_t = 0.0;
  /// Which lattice slots are lit on the kind's region with the most lights: slots_s x slots_t,
  /// column-major by s (mask[i + slots_s * j]), from its first column and row; a door or a shop
  /// front leaves slots empty, and targets repeat the mask so that the density per region stays.
  int slots_s = 1, slots_t = 1;
  std::vector<char> mask = {1};
  bool rows = true;   ///< the regular rows are lit (false: only the ground and / or top row).
  bool edge = false;  ///< regular rows: two columns at the edges' margins (corner lights).
  bool margin_bound = false;  ///< regular rows: as FacadeRow::margin_bound.
  FacadeRow ground;           ///< walls: a ground floor lit unlike the regular rows.
  FacadeRow top;              ///< walls: a row under the top edge unlike the regular rows.
  /// The regular rows' columns (and, off walls, their rows) of the kind's two or more lit regions
  /// lie on one lattice of the whole building (within a tenth of the spacing): at phase_s (phase_t)
  /// from the middle of the building's extent along the region's s (t), modulo the spacing, and
  /// at least least_margin_s (least_margin_t) inside a region's box on the example (a crypt's
  /// front: the same four columns on its recessed wall and on its wider pediment).
  bool aligned = false;
  double phase_s = 0.0, phase_t = 0.0;
  double least_margin_s = 0.0, least_margin_t = 0.0;
};

/// What learn_facade_lights finds on the example.
struct FacadeLightModel {
  Vector3d up = Vector3d::UnitZ();         ///< the example's up (world).
  double sector_azimuth = 0.0;             ///< radians: azimuth of sector 0's centre around up.
  Vector3d azimuth_x = Vector3d::UnitX();  ///< azimuth 0 direction (perpendicular to up).
  std::array<FacadeLattice, kFacadeKeys> lattice;
  struct Source {
    int light = -1;                                 ///< example light index.
    int key = -1;                                   ///< its region's FacadeKey.
    Eigen::Vector2d rel = Eigen::Vector2d::Zero();  ///< (s, t) in its region box, over its size.
    Vector3d normal = Vector3d::UnitZ();            ///< its region's normal (world).
  };
  std::vector<Source> sources;  ///< the example lights on major regions.
  /// False when a lit kind's lights do not form a lattice (fill < 0.3, or a column or row gap
  /// not within 35 % of a whole multiple of the spacing): the caller keeps the texture synthesis
  /// then.
  bool lattice_like = true;
  /// The nearest an example light on a wall comes to a horizontal surface (a ledge, a sill) and
  /// to an underside (an eave, an entablature overhanging its wall), measured from its point on
  /// its region's plane to the voxels' closest points within 2 h (world units; infinity where
  /// none is that near).  lay_facade_lights keeps its lattice points at least this clear, no
  /// more: a crypt's top row of lights 0.16 m under its entablature (h = 0.18 m) was dropped.
  double ledge_clearance = std::numeric_limits<double>::infinity();
  double underside_clearance = std::numeric_limits<double>::infinity();
  /// Lay the aligned kinds' regular rows on their building-wide lattice (FacadeLattice::aligned)
  /// rather than centred on each region: facade_model sets it where that lays the example's own
  /// lights back better than centring does.
  bool aligned = false;
};

/// Learns which region kinds of an example building are lit and with which lattice.  Each light
/// goes to the major planar region (FacadeRegions::major) whose plane is nearest, within 3 h,
/// among those it stands in front of or, facing like its nearest voxel (normals within 25
/// degrees), at most h / 2 behind, with the light's projection inside its
/// box (1 h slack); lights on no major region are left out.  Per region, the lights' s and t
/// are clustered into columns and rows (gaps over 0.75 h split).  On a wall, the bottom row of a
/// region at the building's base is a ground row (FacadeRow) when its columns differ from the
/// row above (count by 2 or more, spacing by over 20 %) or its gap is off the other rows' by over
/// 25 %; the top row is a top row when it differs so from the row below or lies within a fifth of
/// its gap of the top edge (a single row: when nearer the top than the bottom, within 35 % of the
/// height); each keeps its own columns.  Per kind, spacing and margins are the medians over its
/// lit regions; where the walls' margins differ by more than a tenth of the spacing a least margin
/// is kept (as many columns as fit, centred), else a fixed inset, the smallest margin of any lit
/// wall, for every wall facing.  (No h / 2 in that tolerance: box edges and lights are measured
/// well within it, and with it one example read as a least margin at h = 0.25 and as a fixed inset
/// at 0.5.)  Two columns within a fifth of their gap of both edges are edge columns (corner
/// lights).
/// @param[in] shell    the example shell; regions = facade_regions(shell, up).
/// @param[in] lights   K x 3 world positions.
/// @throws std::invalid_argument "facade lattice: ..." when regions do not match the shell.
FacadeLightModel learn_facade_lights(const VoxelShell& shell, const FacadeRegions& regions,
                                     const MatrixX3d& lights, const Vector3d& up);

/// The facade model of an example part, when it has one: its shell reads as an upright building
/// (is_building, is_upright on facade_regions(shell, up)), its lights form lattices per region
/// kind (FacadeLightModel::lattice_like) and at least 80 % of them lie on its major regions;
/// std::nullopt otherwise.  With choose_reading, where a lit kind's regions share one
/// building-wide lattice (FacadeLattice::aligned) and centring on each region does not lay every
/// example light back, the model is laid on the example itself both ways (up to
/// kSelfCheckLights lights) and keeps the one that lays its lights back better.
/// @throws std::invalid_argument as facade_regions and learn_facade_lights do.
std::optional<FacadeLightModel> facade_model(const VoxelShell& shell, const MatrixX3d& lights,
                                             const Vector3d& up, bool choose_reading = true);

/// True when an example part's lights are laid best region by region: facade_model on its shell
/// at `voxel_size` (world units) has a model with two or more lit wall facings or a lit wall
/// facing and a roof or underside lit as a 2-D lattice (lights going round the building; rows on
/// one facade stay the classifier's).  The auto method sends such a part to the
/// synthesis even where the light layout alone reads as chains or a 3-D scatter (roof-edge
/// strings, corner lights, a lit roof beside lit walls).
/// @throws std::invalid_argument for a voxel size that is not finite and > 0.
bool lays_as_facades(const TriangleMesh& mesh, const MatrixX3d& lights, double voxel_size,
                     const Vector3d& up);

/// Lays the learned lattices on a target building's major regions: a region of a lit kind (box
/// area at least a quarter of min_lit_area, or width and height each at least a quarter of
/// min_lit_s and min_lit_t; for walls the least of these over the lit wall facings) gets the kind's
/// lattice (columns centred in the box -- a wall row: on the wall's run at the row's height, the
/// narrower of the runs half a window's height above and below it (a prior: 0.26 x the row spacing,
/// at least h), so a gable end's rows narrow with it -- between the margins, which walls' rows
/// share where their least-margin ranges meet; the count that fits at the learned spacing, or one
/// more when the real count between the margins passes it by 0.55 or more, spread evenly, packed no
/// closer than spacing / 1.2; rows from the bottom margin up), thinned by the kind's mask (columns
/// centred on it and repeated cyclically, rows from the bottom, rows past its top repeating all but
/// its bottom row), each lattice point snapped to the shell voxel facing like the region (normals
/// within 25 degrees) nearest to it along the surface, within 1 h (a point off the region, e.g.
/// past a gable's slope, is dropped, and so is one without its region's surface 1 h around it (at
/// most half the smallest margin) in the region's plane: in a hole of its part, e.g. a window
/// opening whose frame and ledge are another part), at most one light per voxel; regions of an
/// unlit kind get none.  A wall's regular rows are measured from the building's base (the lowest
/// shell point along up: floors continue across setbacks) and kept between the region's bottom
/// (plus the smaller of the first row's height and a tenth of the row spacing: a row of windows
/// goes on over a setback's terrace, its sill just above it) and its top margin; the ground row
/// goes only on regions standing on the base, the top row at its depth below each region's top edge
/// (regular rows within half the example's gap below it give way; no ledge test there).  Edge
/// columns go at the margins of both edges whatever the width.  A wall sector absent from the
/// example takes the walls' pooled lattice.  source_a = source_b = the example light of the same
/// kind nearest in relative box position (normals compared through to_example), blend 0.
/// @param[in] to_example  rotation taking target world directions to the example's (identity
///                        for buildings standing the same way up).
Placements lay_facade_lights(const FacadeLightModel& model, const VoxelShell& shell,
                             const FacadeRegions& regions, const Matrix3d& to_example);

}  // namespace light_transfer
