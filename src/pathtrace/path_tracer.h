// The volumetric path tracer: Lucent's physical reference for translucent stimuli. A closed mesh
// filled with a homogeneous medium (render/medium.h) behind a dielectric boundary (smooth, rough
// GGX, or index-matched), optionally printed with a texture, lit by a booth (a directional lamp
// of small angular radius, or the HDR environment with importance sampling), seen by the camera
// of `lucent render`. Embree casts the rays; all cores; the same image for a seed whatever the
// thread count (every pixel sample has its own random stream).
//
// Estimator: unidirectional path tracing in radiance form. Free flights by spectral MIS over the
// three channels (one distance for all, each channel weighted by its own transmittance), so a
// coloured medium is unbiased; Henyey-Greenstein scattering; next-event estimation from inside
// the medium where the boundary lets a straight shadow ray through (index-matched), and at rough
// boundary vertices through the GGX BSDF, and, under a lamp behind a rough boundary, a connection
// from each scattering point, and from each reflection off the inside of the boundary, through a
// cone of directions around where the lamp's refracted light enters; every way of finding the light is weighted against the others by the power heuristic. Paths end by Russian roulette on their throughput, not at a fixed depth.
// The positions in each pixel are Owen-scrambled Sobol (core/sobol.h): every power-of-two run of
// a pixel's samples is stratified over it, so silhouettes and the glints on them converge faster
// than with independent positions; the rest of each path draws from its own stream.
// A printed texture is a thin pigment layer at the boundary: each crossing transmits sqrt(albedo),
// so light that enters and leaves is filtered by the albedo once.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "core/image.h"
#include "core/mesh.h"
#include "core/result.h"
#include "render/camera.h"
#include "render/medium.h"

namespace lucent::textures {
class EnvironmentSampler;
}
namespace lucent::raytrace {
class RayScene;
}

namespace lucent::pathtrace {

// Which physics the reference simulates. All on: the reference. Each off: what leaving it out
// costs (bench translucency, --effects).
struct Physics {
  int max_scatter = -1;          // scattering events inside the medium; -1: unlimited (roulette)
  bool boundary = true;          // refraction and Fresnel at the surface; off: index-matched
  bool anisotropy = true;        // off: isotropic phase with the same reduced scattering sigma_s (1 - g)
  bool shadows = true;           // off: light reaches every surface point unoccluded
  bool interreflection = true;   // off: light that leaves the object does not meet it again
  bool environment_detail = true;// off: the environment replaced by its mean colour
  bool operator==(const Physics&) const = default;
};

struct Light {
  enum class Kind { Environment, Directional };
  Kind kind = Kind::Directional;
  glm::vec3 direction{0, 1, 0};    // towards the lamp, unit (Directional)
  float radius_deg = 1.0f;         // the lamp's angular radius (Directional)
  glm::vec3 irradiance{3.14159265f}; // at normal incidence (Directional): pi L_i, so white Lambert = L_i cos
  const textures::EnvironmentSampler* environment = nullptr;  // radiance as given (Environment)
  float environment_scale = 1.0f;  // applied to the sampler's radiance
};

struct ReferenceScene {
  const Mesh* mesh = nullptr;       // closed (checked), outward-wound
  const Image* texture = nullptr;   // sRGB-encoded albedo (print texture), UVs needed; optional
  Medium medium;
  Light light;
  Camera camera;
  glm::vec3 background{0.0f};       // what camera rays that miss the object see
};

struct ReferenceOptions {
  int width = 512, height = 512;
  uint64_t seed = 1;
  int threads = 0;                  // 0: all cores
  Physics physics;
  int max_events = 1 << 20;         // a safety net per path (counted as cut), never reached by roulette in practice
  // Under a lamp, behind a rough boundary: at each scattering point also connect through a cone
  // of directions around where the lamp's refracted light comes from (MIS with the other ways;
  // off only to test that it changes nothing but the noise).
  bool guide = true;
  // The same from the boundary's reflections met from inside, where the lamp is behind the face
  // (part of `guide`; off alone only to test that it too changes nothing but the noise).
  bool guide_reflections = true;
};

// The running sums of a render; samples can be added in passes (progressive rendering).
struct Accumulator {
  int width = 0, height = 0, samples = 0;
  std::vector<glm::dvec3> sum;
  std::vector<double> sum_y2;       // of each sample's luminance squared: the noise estimate
  std::vector<double> hits;         // samples that met the object (alpha)
  uint64_t events = 0, leaks = 0, cut = 0;

  Accumulator() = default;
  Accumulator(int w, int h);
  // The mean so far: linear RGBA, alpha = coverage.
  Image image() const;
  // The standard error of each pixel's mean luminance, RMS over the pixels the object covers, as
  // for independent samples (the stratified pixel positions usually make the true error smaller).
  double noise() const;
};

struct Control {
  std::function<void(double fraction)> progress{};  // from one thread at a time
  const std::atomic<bool>* cancel = nullptr;
};

class PathTracer {
 public:
  ~PathTracer();
  PathTracer(const PathTracer&) = delete;
  PathTracer& operator=(const PathTracer&) = delete;

  // Refuses (bad input, naming `source`) a mesh with holes (naming a few of its boundary edges),
  // a texture without UVs, an invalid medium.
  static Result<std::unique_ptr<PathTracer>> build(const ReferenceScene& scene, const ReferenceOptions& options,
                                                   const std::string& source);
  // Adds samples [first, first + count) of every pixel. A cancelled render returns an error and
  // leaves acc as it was.
  Status render(Accumulator& acc, int first, int count, const Control& control = {});
  const ReferenceOptions& options() const { return options_; }

  // One path from o along d (world units), for tests: its radiance, and whether it met the object.
  glm::vec3 trace_path(const glm::vec3& o, const glm::vec3& d, uint64_t stream, bool& hit_object) const;

  struct Impl;

 private:
  explicit PathTracer(std::unique_ptr<Impl> impl, ReferenceOptions options);
  std::unique_ptr<Impl> impl_;
  ReferenceOptions options_;
};

// Millimetres per mesh unit at the medium's print size: size_mm over the mesh's largest
// bounding-box extent (0 when it has none). The coefficients the tracer uses are sigma x this.
float mm_per_unit(const Mesh& mesh, float size_mm);

// Luminance (Rec. 709) of linear RGB.
inline double luminance(const glm::dvec3& c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }

}  // namespace lucent::pathtrace
