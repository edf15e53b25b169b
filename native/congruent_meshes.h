// Congruent-mesh detection: meshes equal up to a similarity (rotation or reflection, uniform
// scale, translation), so that the pipeline solves one representative and transforms its lights.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "progress.h"
#include "types.h"

namespace light_transfer {

struct CongruenceParameters {
  /// Largest vertex deviation |s R rep_i + t - mesh_i| accepted, as a fraction of the mesh's
  /// bounding-box diagonal (float32 world transforms are ~1e-7 exact). [0, 0.1]
  double tolerance = 1e-4;
  /// Accept mirrored copies (det R = -1, e.g. an object with a negative scale).  Point lights
  /// map through a reflection as through a rotation; set false if a caller needs proper frames.
  bool allow_reflection = true;
};

/// x -> scale * rotation * x + translation.
struct SimilarityTransform {
  Matrix3d rotation = Matrix3d::Identity();  ///< orthogonal; det -1 when mirrored
  double scale = 1.0;                        ///< > 0
  Vector3d translation = Vector3d::Zero();   ///< world units

  Vector3d apply(const Vector3d& x) const { return scale * (rotation * x) + translation; }
};

struct Congruence {
  /// Index of the representative mesh (the lowest index of its class; a representative is its
  /// own representative, with the identity transform and error 0).
  int representative = 0;
  /// mesh ≈ transform(representative), vertex by vertex.
  SimilarityTransform transform;
  bool mirrored = false;  ///< det(transform.rotation) = -1
  /// Largest vertex deviation of the fit, world units of this mesh.
  double error = 0.0;
};

/// Groups meshes that are copies of each other up to a similarity.  Candidates share a content
/// hash invariant to rigid motion and uniform scale (vertex and face counts, the faces as
/// unordered vertex-index triples in face order, so a mirrored copy whose winding intake reversed
/// still matches) and close scale-free shape invariants; each candidate is then verified by a
/// least-squares similarity fit (Umeyama) over corresponding vertices, vertex i to vertex i, and
/// accepted when every vertex lies within params.tolerance x its bounding-box diagonal.
/// What is found: moved, rotated, uniformly scaled and (if allowed) mirrored copies with the same
/// vertex and face order, which is what Blender linked duplicates, copied objects and array or
/// instanced copies give after intake.  Not found (left as their own representatives): copies
/// whose vertices or faces were reordered, non-uniformly scaled, or edited beyond the tolerance.
/// Time O(total vertices + faces) plus one fit per candidate whose invariants agree.
/// Deterministic; the result does not depend on the thread count.
/// @param[in] meshes  meshes after intake_mesh (any mesh with finite V and valid F works).
/// @return one Congruence per mesh, in input order.
/// @throws std::invalid_argument "congruent meshes: ..." for a tolerance out of range, a mesh
///         with no vertices or faces, non-finite coordinates or face indices out of range;
///         Cancelled when progress says stop.
std::vector<Congruence> find_congruent_meshes(const std::vector<TriangleMesh>& meshes,
                                              const CongruenceParameters& params = {},
                                              const ProgressCallback& progress = {});

/// The same on meshes held elsewhere (no copies); every pointer must be non-null.
std::vector<Congruence> find_congruent_meshes(const std::vector<const TriangleMesh*>& meshes,
                                              const CongruenceParameters& params = {},
                                              const ProgressCallback& progress = {});

/// A mesh as the surface tests below read it (surface_congruence, near_congruence,
/// stretched_by_vertex_order): its closest-point tree, exact surface moments and point samples,
/// each computed on first use and kept, so that a mesh tested against many (an example part
/// against every target matched to it) builds them once.  The tests give the same results on it
/// as on the mesh.  Const use is thread-safe.  It holds a reference: the mesh must outlive it.
class CongruenceSurface {
 public:
  explicit CongruenceSurface(const TriangleMesh& mesh);
  ~CongruenceSurface();
  CongruenceSurface(const CongruenceSurface&) = delete;
  CongruenceSurface& operator=(const CongruenceSurface&) = delete;

  const TriangleMesh& mesh() const { return mesh_; }

  struct Cache;  ///< what has been computed so far (congruent_meshes.cpp)
  Cache& cache() const { return *cache_; }

 private:
  const TriangleMesh& mesh_;
  std::unique_ptr<Cache> cache_;
};

/// How close two surfaces must be for surface_congruence.
struct SurfaceCongruenceParameters {
  /// Largest distance accepted from a mapped point of one surface to the other surface, as a
  /// fraction of that surface's bounding-box diagonal. (0, 0.1]
  double tolerance = 1e-3;
  bool allow_reflection = true;  ///< accept mirrored copies (det R = -1).
};

/// Whether `target` is `source` up to a similarity, as surfaces: the triangles may differ
/// (re-triangulated, faces split, other vertex order) as long as the two surfaces coincide.
/// Candidates come from the exact surface moments (area, centroid, second moments of the
/// triangles; a re-triangulation does not change them): the scale from the areas, the
/// translation from the centroids, the rotation from the principal axes with every sign (and,
/// where two principal moments tie within 1e-3 of their sum, every turn about the third axis, 5
/// degrees apart); the best few are polished by closest-point Umeyama iterations and verified:
/// every vertex and face centroid of each surface, mapped onto the other, lies within tolerance x
/// the other's bounding-box diagonal of it (CGAL AABB trees; each candidate first on 2000 points
/// each way).  Before any of that, the scale from the areas and the one from the second moments,
/// and the normalised principal moments, must agree within 1e-3.
/// Where all three moments tie (sphere-like parts) no candidate is tried: nullopt.
/// Of several verified transforms (a symmetric part: the best four candidates, every one that
/// fits exactly, and every candidate whose coarse score is within 3 x the best or 0.05 RMS radii
/// of it and that lies at least 12 degrees from one already taken, at most 32 refined: a 4-fold
/// symmetric castle tower has eight equally good turns and the grid of turns sits up to 2.5
/// degrees off each) the one that keeps the surfaces' normals facing alike is kept (a
/// pane's flip would carry a light from inside a lantern to outside), then the one that brings
/// vertex i nearest vertex i (a mirrored copy of a symmetric part that kept its vertex order is
/// the mirror), then the one with the smallest error, proper rotations first.
/// Time O(F log F) when the moments agree, O(F) otherwise. Deterministic.
/// @param[in] source, target  meshes after intake (finite V, valid F, positive area).
/// @return target ≈ transform(source) with its largest deviation (`error`, world units of the
///         target) and `representative` 0, or nullopt.
/// @throws std::invalid_argument "congruent meshes: ..." for a tolerance out of range or a mesh
///         without vertices, faces or area.
std::optional<Congruence> surface_congruence(const TriangleMesh& source, const TriangleMesh& target,
                                             const SurfaceCongruenceParameters& params = {});
/// surface_congruence on surfaces prepared once (the same result).
std::optional<Congruence> surface_congruence(const CongruenceSurface& source,
                                             const CongruenceSurface& target,
                                             const SurfaceCongruenceParameters& params = {});

/// How close two surfaces must be for near_congruence.
struct NearCongruenceParameters {
  /// Distance within which a mapped point counts as on the other surface, as a fraction of that
  /// surface's bounding-box diagonal. (0, 0.1]
  double tolerance = 0.005;
  /// Share of the area of one of the two surfaces (vertices and face centroids, area-weighted)
  /// that must lie on the other: one is (almost) contained in the other. (0.5, 1]
  double inlier_share = 0.98;
  /// Share of the area of the other surface that must lie on the first (faces missing, holes,
  /// the underside left open, a base attached). (0.5, 1]
  double overlap_share = 0.7;
  bool allow_reflection = true;
  /// The places the source's lights are at (source coordinates), which a partial copy must keep:
  /// one with less than overlap_share of the source on it (a model open underneath whose bottom
  /// held a third of its area).  Such a copy is accepted when inlier_share of its own area lies
  /// on the source, partial_share of the source's lies on it, and every mapped place lies within
  /// 2 x its distance to the source plus 2 % of the source's diagonal (both mapped) of it: the
  /// surface each light lit is there, or the side just behind it (a kit piece that is part of the
  /// example, an obelisk's pillar without the spire, lacks the lights' surface by far).  Empty:
  /// no partial copies.
  MatrixX3d lit_places;
  /// Share of the source's area that a partial copy keeps. (0.3, overlap_share]
  double partial_share = 0.5;
};

/// Whether `target` is `source` up to a similarity and small differences: vertices jittered by
/// up to about the tolerance, a few faces missing or holes (open underneath), a coarser or finer
/// triangulation of nearly the same surface.  Candidates come from the surface moments (the
/// scale from the second moments, every sign or turn of the principal axes; normalised moments
/// within 0.05), a coarse trimmed score on 256 points keeps those within 3 x the tolerance, and
/// each is polished by trimmed closest-point Umeyama iterations with the scale free (the closest
/// 90 % of pairs); a map is accepted when inlier_share of the area of one surface and
/// overlap_share of the other's, mapped, lie within tolerance of the other surface.  Of several
/// (a symmetric part) the one bringing vertex i nearest vertex i where that tells (the best under
/// half the next),
/// then the one with more inliers by over 5 % of the area, then proper rotations first, then
/// the least turn (|R - I|: a symmetric part damaged where it stands keeps its lights' side;
/// its images' shares differ by 1-3 % where 5 % of the faces are gone, so a share alone would
/// choose among them by chance).  A stretch of 3 % along
/// one axis fails it (a third of either surface lies off by more than the tolerance).
/// Partial copies (params.lit_places) are found from the anchored starts too: the source's
/// rarest triangles (the largest, on a dense mesh whose triangles are all under 1e-3 of the
/// area) put onto target triangles of their shape and of a size the areas allow.
/// Time O(F log F) when the moments agree, O(F) otherwise.  Deterministic.
/// surface_congruence is the exact test; this one is for targets it rejects.
/// @return target ≈ transform(source), `error` the mean inlier distance (world units of the
///         target), or nullopt.
/// @throws std::invalid_argument "congruent meshes: ..." for parameters out of range or a mesh
///         without vertices, faces or area.
std::optional<Congruence> near_congruence(const TriangleMesh& source, const TriangleMesh& target,
                                          const NearCongruenceParameters& params = {});
/// near_congruence on surfaces prepared once (the same result).
std::optional<Congruence> near_congruence(const CongruenceSurface& source,
                                          const CongruenceSurface& target,
                                          const NearCongruenceParameters& params = {});

/// One copy of a source surface found inside a target mesh.
struct ContainedCopy {
  SimilarityTransform transform;  ///< the copy ≈ transform(source)
  bool mirrored = false;          ///< det(transform.rotation) = -1
  double error = 0.0;             ///< largest distance of a mapped source point to the target
  std::vector<int> faces;         ///< the target faces on the copy (ascending)
};

/// Every copy of `source` up to a similarity inside `target` (several copies of an example
/// joined into one mesh, welded where they touch or not, of different sizes, or with other
/// geometry attached: a base, a sign).  Candidates come from the triangles: the source triangle
/// whose shape (edge length ratios) is rarest in the source, the largest of those, is put onto
/// every target triangle of that shape (both ways round where the target mirrors it); and from
/// connected components: the source's largest component onto every target component it is
/// congruent to (surface_congruence), which finds re-triangulated copies that are components of
/// their own.  A candidate is a copy when every vertex and face centroid of the source, mapped,
/// lies within params.tolerance x the copy's bounding-box diagonal of the target surface and the
/// target faces lying on the mapped source (every vertex and the centroid within that distance
/// of it) have at least 0.99 x its area.  Each copy's map is then the one surface_congruence
/// prefers on those faces (normals facing alike, vertex i nearest vertex i: a turned copy of a
/// symmetric part that kept its vertex order gets its own turn).  Copies claim their faces in
/// turn, so a face belongs to at most one copy.
/// Time O(F log F) for the target's tree (built only when some triangle or component could
/// start a copy) plus, per candidate, a check that usually stops at the first mapped point.
/// Deterministic.
/// @param[in] source, target  meshes after intake (finite V, valid F, positive area).
/// @return the copies in the order their first face appears in the target.
/// @throws std::invalid_argument "congruent meshes: ..." for a tolerance out of range or a mesh
///         without vertices, faces or area.
std::vector<ContainedCopy> find_contained_copies(const TriangleMesh& source,
                                                 const TriangleMesh& target,
                                                 const SurfaceCongruenceParameters& params = {});
/// find_contained_copies of a source prepared once (the same result): its anchor, tree and points
/// are shared by every target it is looked for in.
std::vector<ContainedCopy> find_contained_copies(const CongruenceSurface& source,
                                                 const TriangleMesh& target,
                                                 const SurfaceCongruenceParameters& params = {});

/// x -> linear * x + translation: a similarity times a stretch (linear = R S with R orthogonal
/// and S symmetric positive definite, the polar decomposition).
struct AffineTransform {
  Matrix3d linear = Matrix3d::Identity();
  Vector3d translation = Vector3d::Zero();  ///< world units

  Vector3d apply(const Vector3d& x) const { return linear * x + translation; }
  /// The cube root of |det linear|: the uniform scale with the same volume change.
  double mean_scale() const;
  /// x -> linear^-1 (x - translation); linear must be invertible.
  AffineTransform inverse() const;
};

/// How close two surfaces must be for stretched_congruence, and how much stretch is accepted.
struct StretchedCongruenceParameters {
  /// Distance within which a mapped point counts as on the other surface, as a fraction of that
  /// surface's bounding-box diagonal (near_congruence's default). (0, 0.1]
  double tolerance = 0.005;
  /// Share of the area of each surface (vertices and face centroids, area-weighted) that must
  /// lie on the other, both ways (a stretched copy is whole: both surfaces). (0.5, 1]
  double inlier_share = 0.98;
  /// Largest ratio of the map's largest to its smallest principal stretch (singular values of
  /// `linear`): 2 takes a prop made up to twice as tall or wide, not a post made a plank. [1, 4]
  double max_stretch = 2.0;
  bool allow_reflection = true;
};

/// A target that is the source stretched: target ≈ transform(source) as surfaces.
struct StretchedCongruence {
  AffineTransform transform;
  /// The principal stretches (singular values of transform.linear), descending, world units of
  /// the target per unit of the source.
  Vector3d stretch = Vector3d::Ones();
  bool mirrored = false;  ///< det(transform.linear) < 0
  double error = 0.0;     ///< mean inlier distance, world units of the target
};

/// Whether `target` is `source` under an affine map with a bounded stretch: target ≈ R S source
/// + t with S symmetric positive (a prop made taller or wider, moved, turned, mirrored), the
/// triangles free (re-triangulated, vertices in any order).  Starts: (a) the source's principal
/// axes onto the target's in every order and sign (48 signed permutations; with two tied
/// principal moments on one side, 18 turns of that side's tied plane as well), each axis scaled
/// by the square root of the ratio of the two principal moments (a stretch along the part's
/// axes); (b) both face-centroid sets whitened (mean and covariance, which an affine map carries
/// exactly when it keeps the faces) and turned onto each other by the principal axes of their
/// fourth moments, every sign (any stretch direction).  Starts stretched more than 1.25 x
/// max_stretch are dropped; the 8 best distinct by a trimmed (closest 90 %) mean distance of 96
/// points get 15 two-sided trimmed closest-point affine least-squares iterations (point to
/// plane) on 256 points each way, those within 1.5 x the tolerance 30 more on 1000 each way.  A map
/// is accepted when inlier_share of the area of each surface, mapped, lies within the tolerance of
/// the other and its stretch is at most max_stretch.  Of several (a symmetric part): the one
/// bringing vertex i nearest vertex i where that tells (under half the next), then
/// near_congruence's order (more inliers by over 5 %, then proper), then the one whose rotation
/// (polar part R) turns least. Planar and sphere-like parts (a principal moment under 1e-6 of the
/// sum, or all three tied) give nullopt. A uniform scale is a stretch of 1: surface_congruence and
/// near_congruence are the exact and near tests to try first. Time O(F log F) for the two trees,
/// then up to about 1k starts x 96 plus 8 x 7.7k closest-point queries for a target that is no
/// stretched copy.  Deterministic.
/// @throws std::invalid_argument "congruent meshes: ..." for parameters out of range or a mesh
///         without vertices, faces or area.
std::optional<StretchedCongruence> stretched_congruence(
    const TriangleMesh& source, const TriangleMesh& target,
    const StretchedCongruenceParameters& params = {});

/// The shortcut stretched_congruence takes first, for a target with the source's own triangles
/// (as many vertices and, within 5 %, faces: a prop stretched as it is, the usual way one is made
/// taller, mirrored with either winding, a few faces intake found degenerate on one side only):
/// the affine map taking vertex i onto vertex i by least squares, accepted as the full search
/// accepts a map (inlier_share of each surface within the tolerance, the stretch at most
/// max_stretch; a map between unrelated vertex orders fails it).  Of a symmetric part's images
/// it is the one the full search prefers (vertex i nearest vertex i).  Time O(F log F) for the
/// trees plus 4,000 closest-point queries; nullopt at once for other vertex or face counts.
std::optional<StretchedCongruence> stretched_by_vertex_order(
    const TriangleMesh& source, const TriangleMesh& target,
    const StretchedCongruenceParameters& params = {});
/// stretched_by_vertex_order on surfaces prepared once (the same result).
std::optional<StretchedCongruence> stretched_by_vertex_order(
    const CongruenceSurface& source, const CongruenceSurface& target,
    const StretchedCongruenceParameters& params = {});

/// Number of distinct representatives in a find_congruent_meshes result.
int count_representatives(const std::vector<Congruence>& congruences);

}  // namespace light_transfer
