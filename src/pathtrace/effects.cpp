#include "pathtrace/effects.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "pathtrace/compare.h"

namespace lucent::pathtrace {

std::vector<EffectCost> scene_effects(const ReferenceScene& s) {
  std::vector<EffectCost> out;
  const Medium& m = s.medium;
  const bool scatters = m.sigma_s.x > 0 || m.sigma_s.y > 0 || m.sigma_s.z > 0;
  if (scatters)
    for (int k : {1, 2, 4}) {
      EffectCost e;
      e.name = "scattering beyond " + std::to_string(k);
      e.physics.max_scatter = k;
      out.push_back(e);
    }
  if (m.ior != 1.0f) {
    EffectCost e;
    e.name = "boundary (refraction, Fresnel)";
    e.physics.boundary = false;
    out.push_back(e);
  }
  if (scatters && m.g != 0.0f) {
    EffectCost e;
    e.name = "anisotropic phase";
    e.physics.anisotropy = false;
    out.push_back(e);
  }
  {
    EffectCost e;
    e.name = "shadows";
    e.physics.shadows = false;
    out.push_back(e);
  }
  {
    EffectCost e;
    e.name = "interreflection";
    e.physics.interreflection = false;
    out.push_back(e);
  }
  if (s.light.kind == Light::Kind::Environment) {
    EffectCost e;
    e.name = "environment detail";
    e.physics.environment_detail = false;
    out.push_back(e);
  }
  return out;
}

Result<EffectReport> measure_effects(const ReferenceScene& scene, const ReferenceOptions& options, int spp,
                                     const std::string& source, const Control& control) {
  EffectReport rep;
  rep.effects = scene_effects(scene);
  const size_t renders = rep.effects.size() + 2;
  size_t done = 0;
  auto render = [&](const Physics& ph, uint64_t seed, Image& img, double& seconds) -> Status {
    ReferenceOptions o = options;
    o.physics = ph;
    o.seed = seed;
    Result<std::unique_ptr<PathTracer>> pt = PathTracer::build(scene, o, source);
    if (!pt) return pt.error();
    Accumulator acc(o.width, o.height);
    Control c = control;
    c.progress = [&](double f) {
      if (control.progress) control.progress((double(done) + f) / double(renders));
    };
    const auto t0 = std::chrono::steady_clock::now();
    if (Status s = (*pt)->render(acc, 0, spp, c); !s) return s;
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    img = acc.image();
    ++done;
    return {};
  };
  Image full, again;
  double t_again = 0;
  if (Status s = render(options.physics, options.seed, full, rep.full_seconds); !s) return s.error();
  if (Status s = render(options.physics, options.seed + 7777, again, t_again); !s) return s.error();
  rep.noise_floor = scaled_error(full, again).unscaled_relative_rmse;
  for (EffectCost& e : rep.effects) {
    Image img;
    if (Status s = render(e.physics, options.seed + 7777, img, e.seconds); !s) return s.error();
    e.error = scaled_error(full, img).unscaled_relative_rmse;
    e.contribution = std::sqrt(std::max(0.0, e.error * e.error - rep.noise_floor * rep.noise_floor));
  }
  return rep;
}

Physics choose_physics(const EffectReport& rep, double tolerance) {
  Physics p;
  for (const EffectCost& e : rep.effects) {
    if (!(e.contribution <= tolerance)) continue;
    if (e.physics.max_scatter >= 0) {
      if (p.max_scatter < 0 || e.physics.max_scatter < p.max_scatter) p.max_scatter = e.physics.max_scatter;
    }
    p.boundary = p.boundary && e.physics.boundary;
    p.anisotropy = p.anisotropy && e.physics.anisotropy;
    p.shadows = p.shadows && e.physics.shadows;
    p.interreflection = p.interreflection && e.physics.interreflection;
    p.environment_detail = p.environment_detail && e.physics.environment_detail;
  }
  return p;
}

Result<Physics> parse_physics(const std::string& list) {
  Physics p;
  if (list == "all") return p;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    if (item.rfind("orders=", 0) == 0) {
      char* end = nullptr;
      const long k = std::strtol(item.c_str() + 7, &end, 10);
      if (*end != '\0' || k < 0 || k > 1000000)
        return Error::bad_input("effects: '" + item + "': orders must be a whole number 0 to 1000000");
      p.max_scatter = int(k);
    } else if (item == "no-boundary") {
      p.boundary = false;
    } else if (item == "no-anisotropy") {
      p.anisotropy = false;
    } else if (item == "no-shadows") {
      p.shadows = false;
    } else if (item == "no-interreflection") {
      p.interreflection = false;
    } else if (item == "no-environment-detail") {
      p.environment_detail = false;
    } else {
      return Error::bad_input("effects: unknown effect '" + item +
                              "' (all, auto, report, or a list of orders=N, no-boundary, no-anisotropy, no-shadows, "
                              "no-interreflection, no-environment-detail)");
    }
  }
  return p;
}

}  // namespace lucent::pathtrace
