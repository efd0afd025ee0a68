// The ray-casting scene every stage that casts rays shares (the AO bake, the selection renders,
// the pre-flight's wall thickness, the path tracer): one Embree scene of one mesh. Embree's types
// stay out of this header; code that casts its own rays includes raytrace/embree_scene.h.
#pragma once

#include <memory>

#include "core/mesh.h"
#include "core/result.h"

namespace lucent::raytrace {

// An Embree scene of one mesh (Embree's types stay in the .cpp).
class RayScene {
 public:
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;
  static Result<std::unique_ptr<RayScene>> build(const Mesh& mesh);
  float diagonal() const { return diagonal_; }
  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  RayScene(std::unique_ptr<Impl> impl, float diagonal);
  std::unique_ptr<Impl> impl_;
  float diagonal_;
};

}  // namespace lucent::raytrace
