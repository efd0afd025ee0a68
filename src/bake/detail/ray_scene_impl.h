// RayScene's Embree handles, for the bake and texture code that casts its own rays. Not part of
// the public interface: Embree's types stay out of the headers that the app and tests include.
#pragma once

#include <embree3/rtcore.h>

#include "bake/ao_integrator.h"

namespace lucent::bake {

struct RayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr, scene_front = nullptr;  // scene_front: back-face hits filtered out
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (scene_front) rtcReleaseScene(scene_front);
    if (device) rtcReleaseDevice(device);
  }
};

}  // namespace lucent::bake
