#include "detail/sdf_rays.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "detail/cancel_flag.h"
#include "run_budgets.h"

namespace light_transfer::detail {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Vector = Kernel::Vector_3;
constexpr double kMadFactor = 1.5;  // CGAL_NUMBER_OF_MAD
constexpr double kPi = 3.14159265358979323846;
/// Faces per chunk between progress calls from the calling thread; inside a chunk every face
/// polls the cancel flag (a face of a few hundred rays takes well under a millisecond).
constexpr Eigen::Index kChunk = 8192;

struct DeviceDeleter {
  void operator()(RTCDeviceTy* d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCSceneTy* s) const { rtcReleaseScene(s); }
};
using Device = std::unique_ptr<RTCDeviceTy, DeviceDeleter>;
using Scene = std::unique_ptr<RTCSceneTy, SceneDeleter>;

/// The intersection context of one ray: the Embree context first, then the face to skip.
struct SkipContext {
  RTCIntersectContext context;
  unsigned skip;
};

/// Rejects hits of the ray's own face (CGAL's SkipPrimitiveFunctor).
void skip_own_face(const RTCFilterFunctionNArguments* args) {
  const auto* ctx = reinterpret_cast<const SkipContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    if (RTCHitN_primID(args->hit, args->N, i) == ctx->skip) args->valid[i] = 0;
  }
}

/// CGAL's remove_outliers_and_calculate_sdf_value: (distance, weight) pairs -> SDF value.
double remove_outliers(std::vector<std::pair<double, double>>& rays,
                       std::vector<double>& deviation) {
  const std::size_t n = rays.size();
  if (n == 0) return 0.0;
  if (n == 1) return rays[0].first;
  const std::size_t half = n / 2;
  std::nth_element(rays.begin(), rays.begin() + static_cast<std::ptrdiff_t>(half), rays.end());
  double median = rays[half].first;
  if (n % 2 == 0) {
    median +=
        std::max_element(rays.begin(), rays.begin() + static_cast<std::ptrdiff_t>(half))->first;
    median /= 2.0;
  }
  deviation.clear();
  for (const auto& r : rays) deviation.push_back(std::abs(r.first - median));
  std::nth_element(deviation.begin(), deviation.begin() + static_cast<std::ptrdiff_t>(half),
                   deviation.end());
  double median_deviation = deviation[half];
  if (n % 2 == 0) {
    median_deviation +=
        *std::max_element(deviation.begin(), deviation.begin() + static_cast<std::ptrdiff_t>(half));
    median_deviation /= 2.0;
  }
  double total_weights = 0.0, total_distance = 0.0;
  for (const auto& r : rays) {
    if (std::abs(r.first - median) > median_deviation * kMadFactor) continue;
    total_distance += r.first * r.second;
    total_weights += r.second;
  }
  return total_distance == 0.0 ? median : total_distance / total_weights;
}

struct DiskSample {
  double x, y, weight;
};

/// CGAL's Vogel_disk_sampling<uniform = false>.
std::vector<DiskSample> vogel_disk(int count) {
  const double golden_ratio = 3.0 - std::sqrt(5.0);
  std::vector<DiskSample> samples;
  for (int i = 0; i < count; ++i) {
    const double q = i * golden_ratio * kPi;
    const double r = static_cast<double>(i) / count;
    samples.push_back({r * std::cos(q), r * std::sin(q), 1.0});
  }
  return samples;
}

}  // namespace

double ray_box_overlap(const MatrixX3d& V, const MatrixX3i& F, const std::vector<unsigned>& faces) {
  // Faces around one vertex all have that vertex in their box: a vertex of d faces puts each of
  // its d faces' ray origins inside about d boxes (d^2 tests; an ordinary vertex has d <= 8).
  std::vector<std::int64_t> valence(static_cast<std::size_t>(V.rows()), 0);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (unsigned f : faces) {
    for (int c = 0; c < 3; ++c) {
      ++valence[static_cast<std::size_t>(F(f, c))];
      lo = lo.cwiseMin(V.row(F(f, c)).transpose());
      hi = hi.cwiseMax(V.row(F(f, c)).transpose());
    }
  }
  double fan = 0.0;
  for (std::int64_t d : valence) fan += static_cast<double>(std::max<std::int64_t>(0, d * d - 64));
  // A ray crosses a box with odds about its surface area over the scene's: the faces' boxes'
  // total area over the scene box's is the boxes a ray meets (about 4 on an ordinary mesh; a
  // fan of n needle triangles across the scene, n / 8).  Sizes relative to the scene's largest
  // side, so that no product overflows.
  const Eigen::Vector3d scale = (0.5 * hi - 0.5 * lo);
  const double unit = scale.maxCoeff();
  if (!(unit > 0.0)) return fan;
  auto area = [](const Eigen::Vector3d& e) {
    return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
  };
  const double scene_area = area(scale / unit);
  double boxes = 0.0;
  for (unsigned f : faces) {
    Eigen::Vector3d a = V.row(F(f, 0)).transpose() / unit, b = a;
    for (int c = 1; c < 3; ++c) {
      a = a.cwiseMin(V.row(F(f, c)).transpose() / unit);
      b = b.cwiseMax(V.row(F(f, c)).transpose() / unit);
    }
    boxes += area(0.5 * (b - a));
  }
  const double met = scene_area > 0.0 ? boxes / scene_area : 0.0;
  return fan + static_cast<double>(faces.size()) * std::max(0.0, met - 32.0);
}

void check_ray_overlap(const MatrixX3d& V, const MatrixX3i& F, const std::vector<unsigned>& faces,
                       int rays, const std::string& stage) {
  const double tests = ray_box_overlap(V, F, faces) * rays;
  if (!(tests > static_cast<double>(kMaxRayBoxTests))) return;
  std::ostringstream what;
  what.precision(2);
  what << stage << ": the mesh's triangles are too long and thin to cast rays through (about "
       << std::scientific << tests << " ray-triangle tests beyond an ordinary mesh's for " << rays
       << " rays a face; the limit is " << static_cast<double>(kMaxRayBoxTests)
       << "): a polygon of thousands of vertices fanned into needle triangles, or a vertex "
          "shared by thousands of faces; triangulate such polygons evenly (e.g. Blender's "
          "Triangulate with Beauty)";
  throw std::invalid_argument(what.str());
}

VectorXd sdf_ray_values(const MatrixX3d& V, const MatrixX3i& F, double cone_angle, int rays,
                        const ProgressCallback& progress, double from, double to,
                        const std::string& stage) {
  const Eigen::Index m = F.rows();
  VectorXd values = VectorXd::Constant(m, -1.0);
  auto point = [&V](int v) { return Point(V(v, 0), V(v, 1), V(v, 2)); };

  // Non-degenerate faces go into the scene (CGAL's tree skips collinear ones); their box gives
  // the segment length.
  std::vector<unsigned> face_of_primitive;
  face_of_primitive.reserve(static_cast<std::size_t>(m));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (Eigen::Index f = 0; f < m; ++f) {
    if (CGAL::collinear(point(F(f, 0)), point(F(f, 1)), point(F(f, 2)))) continue;
    face_of_primitive.push_back(static_cast<unsigned>(f));
    for (int c = 0; c < 3; ++c) {
      lo = lo.cwiseMin(V.row(F(f, c)).transpose());
      hi = hi.cwiseMax(V.row(F(f, c)).transpose());
    }
  }
  CancelFlag cancel(progress, stage, from, to);
  cancel.check(0.0);
  if (face_of_primitive.empty()) return values;
  check_ray_overlap(V, F, face_of_primitive, rays, stage);
  // Embree takes float coordinates relative to the box centre, and asserts (aborting the
  // process) on ray origins beyond FLT_LARGE (1.8e18): a box far from unit size is handed to it
  // scaled by a power of two, which is exact in floating point, so rays hit the same faces at
  // every scale and a box of ordinary size is passed unchanged.
  const Eigen::Vector3d half = 0.5 * hi - 0.5 * lo;  // no overflow for any finite V
  const double half_extent = half.maxCoeff();
  const int exponent = half_extent > 0x1p40 || half_extent < 0x1p-40 ? std::ilogb(half_extent) : 0;
  const double to_scene = std::ldexp(1.0, -exponent);
  const double from_scene = std::ldexp(1.0, exponent);
  const double scene_diagonal = 2.0 * (half * to_scene).norm();
  const double max_diagonal = scene_diagonal * from_scene;  // world units, may be +inf
  Eigen::Vector3d centre = 0.5 * (lo + hi);
  if (!centre.allFinite()) centre = 0.5 * lo + 0.5 * hi;

  Device device(rtcNewDevice("verbose=0"));
  if (!device) throw std::runtime_error(stage + ": Embree could not create a device");
  Scene scene(rtcNewScene(device.get()));
  rtcSetSceneFlags(scene.get(), RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene.get(), RTC_BUILD_QUALITY_HIGH);
  // The BVH build of a large mesh takes seconds: Embree's build threads poll the flag, and a
  // false return aborts the build.
  rtcSetSceneProgressMonitorFunction(
      scene.get(), [](void* flag, double) { return static_cast<CancelFlag*>(flag)->poll(0.0); },
      &cancel);
  RTCGeometry geometry = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               static_cast<std::size_t>(V.rows())));
  auto* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), face_of_primitive.size()));
  if (!vertices || !indices) {
    rtcReleaseGeometry(geometry);
    throw std::runtime_error(stage + ": Embree could not allocate the mesh buffers");
  }
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    for (int c = 0; c < 3; ++c)
      vertices[3 * v + c] = static_cast<float>(V(v, c) * to_scene - centre(c) * to_scene);
  }
  for (std::size_t p = 0; p < face_of_primitive.size(); ++p) {
    for (int c = 0; c < 3; ++c)
      indices[3 * p + c] = static_cast<unsigned>(F(face_of_primitive[p], c));
  }
  rtcSetGeometryIntersectFilterFunction(geometry, skip_own_face);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene.get(), geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene.get());
  cancel.throw_if_cancelled();
  if (rtcGetDeviceError(device.get()) != RTC_ERROR_NONE) {
    throw std::runtime_error(stage + ": Embree could not build the ray-casting scene");
  }

  const std::vector<DiskSample> disk = vogel_disk(rays);
  const double normal_multiplier = std::cos(cone_angle / 2.0);
  const double disk_multiplier = std::sin(cone_angle / 2.0);
  // primitive index of each face (faces outside the scene never skip anything they could hit)
  std::vector<unsigned> primitive_of_face(static_cast<std::size_t>(m), RTC_INVALID_GEOMETRY_ID);
  for (std::size_t p = 0; p < face_of_primitive.size(); ++p) {
    primitive_of_face[face_of_primitive[p]] = static_cast<unsigned>(p);
  }

  auto face_value = [&](unsigned f, std::vector<std::pair<double, double>>& distances,
                        std::vector<double>& deviation) -> double {
    if (primitive_of_face[f] == RTC_INVALID_GEOMETRY_ID) return -1.0;  // collinear
    const Point p1 = point(F(f, 0)), p2 = point(F(f, 1)), p3 = point(F(f, 2));
    const Point center = CGAL::centroid(p1, p2, p3);
    Vector normal = CGAL::normal(p2, p1, p3);  // inward
    normal = normal * (1.0 / std::sqrt(normal.squared_length()));
    if (!(normal == normal)) return -1.0;
    const Kernel::Plane_3 plane(center, normal);
    Vector v1 = plane.base1(), v2 = plane.base2();
    v1 = v1 * (1.0 / std::sqrt(v1.squared_length()));
    v2 = v2 * (1.0 / std::sqrt(v2.squared_length()));
    const Vector scaled_normal = normal * normal_multiplier;
    const Eigen::Vector3d origin(center.x(), center.y(), center.z());

    SkipContext ctx;
    rtcInitIntersectContext(&ctx.context);
    ctx.skip = primitive_of_face[f];
    distances.clear();
    for (const DiskSample& s : disk) {
      const Vector direction =
          scaled_normal + (v1 * (disk_multiplier * s.x) + v2 * (disk_multiplier * s.y));
      const Eigen::Vector3d d =
          Eigen::Vector3d(direction.x(), direction.y(), direction.z()).normalized();
      RTCRayHit rh;
      rh.ray.org_x = static_cast<float>(origin.x() * to_scene - centre.x() * to_scene);
      rh.ray.org_y = static_cast<float>(origin.y() * to_scene - centre.y() * to_scene);
      rh.ray.org_z = static_cast<float>(origin.z() * to_scene - centre.z() * to_scene);
      rh.ray.dir_x = static_cast<float>(d.x());
      rh.ray.dir_y = static_cast<float>(d.y());
      rh.ray.dir_z = static_cast<float>(d.z());
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = static_cast<float>(scene_diagonal);
      rh.ray.time = 0.0f;
      rh.ray.mask = 0xFFFFFFFFu;
      rh.ray.id = 0;
      rh.ray.flags = 0;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene.get(), &ctx.context, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      // The hit face's outward normal (CGAL: normal(v1, v2, v3)) in double; the ray counts only
      // if it leaves through the face's front.
      const unsigned g = face_of_primitive[rh.hit.primID];
      const Eigen::Vector3d a = V.row(F(g, 0)).transpose();
      const Eigen::Vector3d n =
          (V.row(F(g, 1)).transpose() - a).cross(V.row(F(g, 2)).transpose() - a);
      const double facing = d.dot(n);
      double t = static_cast<double>(rh.ray.tfar) * from_scene;
      if (facing != 0.0) {
        const double exact = (a - origin).dot(n) / facing;  // the hit on the face's plane
        if (std::isfinite(exact) && std::abs(exact - t) <= 1e-3 * max_diagonal) t = exact;
      }
      if (!(facing > 0.0) || !(t > 0.0)) continue;
      distances.emplace_back(t, s.weight);
    }
    if (distances.empty()) return -1.0;
    return remove_outliers(distances, deviation);
  };

  for (Eigen::Index begin = 0; begin < m; begin += kChunk) {
    const Eigen::Index end = std::min(m, begin + kChunk);
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(begin, end, 64),
                      [&](const tbb::blocked_range<Eigen::Index>& range) {
                        std::vector<std::pair<double, double>> distances;
                        std::vector<double> deviation;
                        distances.reserve(disk.size());
                        deviation.reserve(disk.size());
                        for (Eigen::Index f = range.begin(); f != range.end(); ++f) {
                          if (!cancel.poll(static_cast<double>(begin) / m)) return;
                          values(f) = face_value(static_cast<unsigned>(f), distances, deviation);
                        }
                      });
    cancel.check(static_cast<double>(end) / m);
  }
  return values;
}

}  // namespace light_transfer::detail
