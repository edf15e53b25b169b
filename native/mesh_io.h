// Mesh file reading: any polygon-soup format CGAL reads (OBJ, OFF, PLY, STL, ...), triangulated.
#pragma once

#include <string>

#include "progress.h"
#include "types.h"

namespace light_transfer {

struct MeshFile {
  /// The file's vertices and its polygons fan-triangulated (v0, vi, vi+1), in file order.
  /// Not validated or repaired: pass it through intake_mesh before any algorithm.
  TriangleMesh mesh;
  /// #mesh.F: index of the file polygon each triangle came from, in [0, polygon_count).
  VectorXi face_to_polygon;
  /// Number of polygons in the file, including ones with fewer than 3 vertices (no triangle).
  int polygon_count = 0;
};

/// Reads a mesh file as a polygon soup with CGAL::IO::read_polygon_soup; the format is chosen
/// by the file extension (.obj, .off, .ply, .stl, .ts, .vtp, ...).
/// @param[in] path  file path.
/// @param[in] progress  called as progress(fraction, "reading mesh file") at least every 0.05 s
///            while the file is read (the fraction stays 0 until the end: CGAL's readers do not
///            say how far they are); may be empty.  With a callback the reading runs as an
///            abandonable call (detail/abandonable_call.h): a cancel returns within one poll,
///            and the abandoned reading stops at its next point, polygon or index.
/// @return the triangulated soup and the map from triangles to file polygons.
/// @throws std::invalid_argument "mesh file: ..." naming the path when the file is missing,
///         unreadable, of an unknown format, empty, has a vertex coordinate that is not finite
///         (NaN or infinite), or refers to vertices it does not have;
///         Cancelled when progress returns false.
MeshFile read_mesh_file(const std::string& path, const ProgressCallback& progress = {});

}  // namespace light_transfer
