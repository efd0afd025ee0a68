// RayScene's Embree handles and ray set-up, for the library code that casts its own rays (bake/,
// textures/, print/, pathtrace/). Not for the app or tests: Embree's types stay out of the headers
// they include.
#pragma once

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/vec3.hpp>

#include "raytrace/ray_scene.h"

namespace lucent::raytrace {

struct RayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr, scene_front = nullptr;  // scene_front: back-face hits filtered out
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (scene_front) rtcReleaseScene(scene_front);
    if (device) rtcReleaseDevice(device);
  }
};

// Lane k of a packet of 16 rays from o along d, up to tfar.
inline void set_ray(RTCRay16& rays, int k, const glm::vec3& o, const glm::vec3& d, float tfar) {
  rays.org_x[k] = o.x;
  rays.org_y[k] = o.y;
  rays.org_z[k] = o.z;
  rays.dir_x[k] = d.x;
  rays.dir_y[k] = d.y;
  rays.dir_z[k] = d.z;
  rays.tnear[k] = 0.0f;
  rays.tfar[k] = tfar;
  rays.time[k] = 0.0f;
  rays.mask[k] = 0xffffffffu;
  rays.id[k] = unsigned(k);
  rays.flags[k] = 0;
}

// A single occlusion ray from o along d, up to tfar (for streams: rtcOccluded1M).
inline RTCRay occlusion_ray(const glm::vec3& o, const glm::vec3& d, float tfar) {
  RTCRay r{};
  r.org_x = o.x;
  r.org_y = o.y;
  r.org_z = o.z;
  r.dir_x = d.x;
  r.dir_y = d.y;
  r.dir_z = d.z;
  r.tnear = 0.0f;
  r.tfar = tfar;
  r.mask = 0xffffffffu;
  return r;
}

// A single ray for a closest-hit query, no hit recorded yet.
inline RTCRayHit ray_hit(const glm::vec3& o, const glm::vec3& d, float tnear) {
  RTCRayHit rh{};
  rh.ray.org_x = o.x;
  rh.ray.org_y = o.y;
  rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x;
  rh.ray.dir_y = d.y;
  rh.ray.dir_z = d.z;
  rh.ray.tnear = tnear;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xffffffffu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

}  // namespace lucent::raytrace
