// One function per area of the core; each adds its functions to the module.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <stdexcept>

#include "lights.h"
#include "progress.h"

namespace light_transfer::python {

void bind_mesh(pybind11::module_& m);          // mesh intake, mesh file reading
void bind_segmentation(pybind11::module_& m);  // SDF values and segmentation
void bind_voxels(pybind11::module_& m);        // voxel shell, PCA frame, geodesics
void bind_transfer(pybind11::module_& m);      // part matching, auto method, the one-call pipeline
void bind_mst(pybind11::module_& m);           // MST transfer and refinement
void bind_synthesis(pybind11::module_& m);     // patch-synthesis transfer
void bind_congruent(pybind11::module_& m);     // congruent-mesh detection
void bind_ranges(pybind11::module_& m);        // the table of parameter ranges, as data

/// Wraps an optional Python callable progress(fraction, stage) -> bool|None so that the native
/// code may call it with the GIL released.  The return value is taken by its truth, as Python's
/// `if` would: None or any true value means "go on", False (0, empty...) cancels; an object
/// whose truth cannot be taken raises its own error.
inline ProgressCallback wrap_progress(const pybind11::object& callable) {
  if (callable.is_none()) return {};
  if (!PyCallable_Check(callable.ptr()))
    throw std::invalid_argument("progress must be a callable(fraction, stage) or None");
  // The reference is dropped under the GIL whichever thread releases the last copy.
  std::shared_ptr<pybind11::object> held(new pybind11::object(callable), [](pybind11::object* o) {
    pybind11::gil_scoped_acquire gil;
    delete o;
  });
  return [held](double fraction, const std::string& stage) {
    pybind11::gil_scoped_acquire gil;
    pybind11::object r = (*held)(fraction, stage);
    if (r.is_none()) return true;
    const int truth = PyObject_IsTrue(r.ptr());
    if (truth < 0) throw pybind11::error_already_set();
    return truth != 0;
  };
}

/// A layout method's placements as a dict of numpy arrays: voxel, positions, source_a,
/// source_b, blend (the keys refine_lights takes back).
inline pybind11::dict placements_dict(const Placements& placements) {
  pybind11::dict d;
  d["voxel"] = placements.voxel;
  d["positions"] = placements.positions;
  d["source_a"] = placements.source_a;
  d["source_b"] = placements.source_b;
  d["blend"] = placements.blend;
  return d;
}

}  // namespace light_transfer::python
