#include "raytrace/ray_scene.h"

#include <algorithm>

#include "raytrace/embree_scene.h"

namespace lucent::raytrace {

namespace {

// Occlusion filter: a hit on a face seen from behind (geometric normal along the ray) is ignored.
void front_faces_only(const RTCFilterFunctionNArguments* args) {
  RTCRayN* ray = args->ray;
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const float dx = RTCRayN_dir_x(ray, args->N, i);
    const float dy = RTCRayN_dir_y(ray, args->N, i);
    const float dz = RTCRayN_dir_z(ray, args->N, i);
    const float nx = RTCHitN_Ng_x(args->hit, args->N, i), ny = RTCHitN_Ng_y(args->hit, args->N, i),
                nz = RTCHitN_Ng_z(args->hit, args->N, i);
    if (dx * nx + dy * ny + dz * nz > 0.0f) args->valid[i] = 0;
  }
}

RTCScene make_scene(RTCDevice device, const Mesh& mesh, bool filter) {
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), mesh.positions.size()));
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    v[3 * i] = mesh.positions[i].x;
    v[3 * i + 1] = mesh.positions[i].y;
    v[3 * i + 2] = mesh.positions[i].z;
  }
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), mesh.triangle_count()));
  std::copy(mesh.indices.begin(), mesh.indices.end(), idx);
  if (filter) rtcSetGeometryOccludedFilterFunction(geom, front_faces_only);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  return scene;
}

}  // namespace

RayScene::RayScene(std::unique_ptr<Impl> impl, float diagonal) : impl_(std::move(impl)), diagonal_(diagonal) {}
RayScene::~RayScene() = default;

Result<std::unique_ptr<RayScene>> RayScene::build(const Mesh& mesh) {
  if (mesh.triangle_count() == 0) return Error::bad_input("ray scene: the mesh has no triangles");
  auto impl = std::make_unique<Impl>();
  impl->device = rtcNewDevice("threads=0");
  if (!impl->device) return Error::runtime("Embree: cannot create a device");
  impl->scene = make_scene(impl->device, mesh, false);
  impl->scene_front = make_scene(impl->device, mesh, true);
  if (rtcGetDeviceError(impl->device) != RTC_ERROR_NONE) return Error::runtime("Embree: the scene could not be built");
  return std::unique_ptr<RayScene>(new RayScene(std::move(impl), compute_bounds(mesh).diagonal()));
}

}  // namespace lucent::raytrace
