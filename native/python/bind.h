// One function per area of the core; each adds its functions to the module.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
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
/// True once the interpreter finalizes: a thread that takes the GIL then is stopped inside
/// the acquisition by a forced unwind, which the core's catch blocks cannot swallow (glibc
/// aborts: "exception not rethrown").  A native call on a daemon thread meets it at exit.
inline bool interpreter_finalizing() {
#if PY_VERSION_HEX >= 0x030D0000
  return Py_IsFinalizing() != 0;
#else
  return _Py_IsFinalizing() != 0;
#endif
}

/// The native calls whose progress callback is alive, and whether the interpreter exits.
struct LiveCallbacks {
  std::mutex mutex;
  std::condition_variable none_left;
  int count = 0;
  std::atomic<bool> exiting{false};
};
inline LiveCallbacks& live_callbacks() {
  static LiveCallbacks live;
  return live;
}

/// An atexit hook (module.cpp): every callback says stop from now on, and the interpreter
/// waits (at most 5 s, the GIL released) until the native calls that have one have returned,
/// before Python stops its daemon threads: a run on a daemon thread at exit (a script that
/// ends, Blender quitting) then ends with the process instead of aborting it when its thread
/// takes the GIL back.
inline void stop_native_calls_at_exit() {
  LiveCallbacks& live = live_callbacks();
  live.exiting.store(true);
  pybind11::gil_scoped_release release;
  std::unique_lock<std::mutex> lock(live.mutex);
  live.none_left.wait_for(lock, std::chrono::seconds(5), [&] { return live.count == 0; });
}

inline ProgressCallback wrap_progress(const pybind11::object& callable) {
  if (callable.is_none()) return {};
  if (!PyCallable_Check(callable.ptr()))
    throw std::invalid_argument("progress must be a callable(fraction, stage) or None");
  // The reference is dropped under the GIL whichever thread releases the last copy (left to
  // the dying interpreter once it finalizes).
  {
    std::lock_guard<std::mutex> lock(live_callbacks().mutex);
    ++live_callbacks().count;
  }
  std::shared_ptr<pybind11::object> held(new pybind11::object(callable), [](pybind11::object* o) {
    if (!interpreter_finalizing()) {
      pybind11::gil_scoped_acquire gil;
      delete o;
    }
    LiveCallbacks& live = live_callbacks();
    std::lock_guard<std::mutex> lock(live.mutex);
    if (--live.count == 0) live.none_left.notify_all();
  });
  return [held](double fraction, const std::string& stage) {
    // The process is ending: stop, without touching the GIL.
    if (live_callbacks().exiting.load() || interpreter_finalizing()) return false;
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
