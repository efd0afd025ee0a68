#include "pathtrace/path_tracer.h"
#include "core/colour.h"
#include "core/parallel.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include <glm/geometric.hpp>

#include "raytrace/embree_scene.h"
#include "raytrace/sampling.h"
#include "core/hash.h"
#include "core/sobol.h"
#include "core/topology.h"
#include "pathtrace/scattering.h"
#include "render/environment.h"
#include "textures/eq2.h"
#include "textures/selection_render.h"

namespace lucent::pathtrace {

namespace {

// Each pixel sample's own stream (splitmix64, 24-bit floats in [0, 1)).
struct Rng : SplitMix64 {
  float next() { return uniform_float(); }
};

struct Hit {
  float t = 0.0f;
  glm::vec3 p{0}, ng{0}, ns{0};  // ng, ns: outward (the mesh's winding)
  glm::vec2 uv{0};
  uint32_t prim = 0;
  float u = 0.0f, v = 0.0f;
  bool complete = false;  // p, ng, ns, uv filled in
};

float max3(const glm::vec3& v) { return std::max(v.x, std::max(v.y, v.z)); }

// The point of triangle abc nearest to p (Ericson, Real-Time Collision Detection, 5.1.5: by the
// Voronoi region of p among the corners, edges and face).
glm::vec3 closest_point_on_triangle(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::vec3 ab = b - a, ac = c - a, ap = p - a;
  const float d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0f && d2 <= 0.0f) return a;
  const glm::vec3 bp = p - b;
  const float d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0f && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f) return a + (d1 / (d1 - d3)) * ab;
  const glm::vec3 cp = p - c;
  const float d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0f && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f) return a + (d2 / (d2 - d6)) * ac;
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0.0f && (d4 - d3) >= 0.0f && (d5 - d6) >= 0.0f) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const float den = va + vb + vc;
  if (!(std::abs(den) > 0.0f)) return a;  // a degenerate triangle: its first corner
  const float v = vb / den, w = vc / den;
  return a + ab * v + ac * w;
}

float power_heuristic(float a, float b) {
  const float a2 = a * a, b2 = b * b;
  return a2 + b2 > 0.0f && std::isfinite(a2 + b2) ? a2 / (a2 + b2) : (a > b ? 1.0f : 0.0f);
}

glm::vec3 finite_or_zero(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) ? glm::max(v, glm::vec3(0.0f)) : glm::vec3(0.0f);
}

}  // namespace

struct PathTracer::Impl {
  std::unique_ptr<raytrace::RayScene> rays;
  Mesh mesh;
  int tex_w = 0, tex_h = 0;
  std::vector<glm::vec3> pigment;  // per texel: sqrt(linear albedo), the transmittance of one crossing
  glm::vec3 sigma_s{0}, sigma_t{0};  // per world unit
  float g = 0.0f, ior = 1.0f, alpha = 0.0f;
  bool volume = false, scattering = false, null_boundary = true;
  float mfp = 0.0f, sigma_min = 0.0f;  // the longest mean free path, the smallest extinction (world units)
  // The free-flight shortcut: after a scattering event whose known free radius fell below
  // query_below mean free paths, the distance to the nearest surface is asked for (up to
  // query_limit of them; a larger query visits more triangles). On the back-lit bunny in marble
  // (128 x 128, 16 spp, one thread): 3.0 s with (1, 2), against 3.9 s never asking, 3.4 s with
  // (1, 8) and 3.1-3.3 s with (0.5, 1), (1, 1.5), (1.5, 2), (2, 4), (1, 3).
  float query_below = 1.0f, query_limit = 2.0f;
  Physics physics;
  Light light;
  float cos_radius = 1.0f, cone_pdf = 0.0f;
  bool guided = false;       // the guided connection through a rough boundary to a lamp
  bool guided_reflections = false;  // the same from the boundary's inner reflections
  float guide_cos = 1.0f;    // its cone's half-angle cosine
  glm::vec3 lamp_radiance{0.0f};
  std::unique_ptr<textures::EnvironmentSampler> mean_environment;  // environment_detail off
  const textures::EnvironmentSampler* env = nullptr;
  float env_scale = 1.0f;
  Camera camera;
  glm::vec3 background{0.0f};
  float eps = 1e-5f;
  int max_events = 1 << 20;

  // tnear: where the ray starts counting (a ray leaving the surface starts at the hit point, so
  // that lengths through the medium are measured from the surface itself).
  bool intersect(const glm::vec3& o, const glm::vec3& d, Hit& h, float tnear = 0.0f, bool complete = true) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh = raytrace::ray_hit(o, d, tnear);
    rtcIntersect1(rays->impl().scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    h.t = rh.ray.tfar;
    h.prim = rh.hit.primID;
    h.u = rh.hit.u;
    h.v = rh.hit.v;
    h.complete = false;
    if (complete) complete_hit(o, d, h);
    return true;
  }

  // The hit point's position, normals and UV: only for hits the path actually reaches (a flight
  // that scatters first needs the distance alone).
  void complete_hit(const glm::vec3& o, const glm::vec3& d, Hit& h) const {
    if (h.complete) return;
    const uint32_t* tri = &mesh.indices[size_t(h.prim) * 3];
    const float u = h.u, v = h.v, w = 1.0f - u - v;
    const glm::vec3 &p0 = mesh.positions[tri[0]], &p1 = mesh.positions[tri[1]], &p2 = mesh.positions[tri[2]];
    h.p = o + h.t * d;
    glm::vec3 ng = glm::cross(p1 - p0, p2 - p0);
    const float nl = glm::length(ng);
    ng = nl > 0.0f && std::isfinite(nl) ? ng / nl : -d;
    glm::vec3 ns = w * mesh.normals[tri[0]] + u * mesh.normals[tri[1]] + v * mesh.normals[tri[2]];
    const float sl = glm::length(ns);
    ns = sl > 1e-12f && std::isfinite(sl) ? ns / sl : ng;
    if (glm::dot(ns, ng) < 0.0f) ns = ng;  // a normal that disagrees with the winding: trust the winding
    h.ng = ng;
    h.ns = ns;
    if (!mesh.uvs.empty()) h.uv = w * mesh.uvs[tri[0]] + u * mesh.uvs[tri[1]] + v * mesh.uvs[tri[2]];
    h.complete = true;
  }


  // The distance from p to the nearest triangle, or `limit` when none is nearer (Embree's point
  // query with the closest point on each candidate triangle).
  float surface_distance(const glm::vec3& p, float limit) const {
    if (!(limit > 0.0f)) return 0.0f;
    RTCPointQuery q;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.time = 0.0f;
    q.radius = limit;
    RTCPointQueryContext ctx;
    rtcInitPointQueryContext(&ctx);
    rtcPointQuery(rays->impl().scene, &q, &ctx, &Impl::closest_triangle, const_cast<Impl*>(this));
    return std::max(0.0f, q.radius * 0.999f - eps);
  }
  static bool closest_triangle(RTCPointQueryFunctionArguments* a) {
    const Impl& im = *static_cast<const Impl*>(a->userPtr);
    const uint32_t* tri = &im.mesh.indices[size_t(a->primID) * 3];
    const glm::vec3 p(a->query->x, a->query->y, a->query->z);
    const float dist = glm::length(p - closest_point_on_triangle(p, im.mesh.positions[tri[0]], im.mesh.positions[tri[1]],
                                                                  im.mesh.positions[tri[2]]));
    if (!(dist < a->query->radius)) return false;
    a->query->radius = dist;
    return true;
  }

  bool occluded(const glm::vec3& o, const glm::vec3& d) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r = raytrace::occlusion_ray(o, d, std::numeric_limits<float>::infinity());
    rtcOccluded1(rays->impl().scene, &ctx, &r);
    return r.tfar < 0.0f;
  }

  // The pigment's transmittance at a UV (bilinear; (0, 0) is the image's bottom-left corner).
  glm::vec3 pigment_at(const glm::vec2& uv) const {
    if (pigment.empty()) return glm::vec3(1.0f);
    const float x = std::clamp(uv.x * float(tex_w) - 0.5f, 0.0f, float(tex_w - 1));
    const float y = std::clamp((1.0f - uv.y) * float(tex_h) - 0.5f, 0.0f, float(tex_h - 1));
    if (!std::isfinite(x) || !std::isfinite(y)) return glm::vec3(1.0f);
    const int x0 = int(x), y0 = int(y), x1 = std::min(x0 + 1, tex_w - 1), y1 = std::min(y0 + 1, tex_h - 1);
    const float fx = x - float(x0), fy = y - float(y0);
    auto at = [&](int xx, int yy) { return pigment[size_t(yy) * size_t(tex_w) + size_t(xx)]; };
    return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) + fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
  }

  // A direction towards the light, its pdf per steradian and the radiance arriving along it.
  bool sample_light(Rng& rng, glm::vec3& wl, float& pdf, glm::vec3& le) const {
    const float u1 = rng.next(), u2 = rng.next();
    if (env) {
      wl = env->sample(u1, u2, pdf, le);
      le *= env_scale;
      return pdf > 0.0f;
    }
    const float cos_t = 1.0f - u1 * (1.0f - cos_radius), sin_t = std::sqrt(std::max(0.0f, 1.0f - cos_t * cos_t));
    const float phi = 2.0f * kPi * u2;
    glm::vec3 t, b;
    basis(light.direction, t, b);
    wl = glm::normalize(sin_t * std::cos(phi) * t + sin_t * std::sin(phi) * b + cos_t * light.direction);
    pdf = cone_pdf;
    le = lamp_radiance;
    return true;
  }
  float light_pdf(const glm::vec3& w) const {
    if (env) return env->pdf(w);
    return glm::dot(w, light.direction) >= cos_radius ? cone_pdf : 0.0f;
  }
  glm::vec3 light_radiance(const glm::vec3& w) const {
    if (env) return env->radiance(w) * env_scale;
    return glm::dot(w, light.direction) >= cos_radius ? lamp_radiance : glm::vec3(0.0f);
  }

  // Radiance arriving along a ray that leaves the scene; `specular`: its direction was not drawn
  // from a density that light sampling shares.
  // The pdfs, at the last scattering vertex, of the direction that led straight to the boundary
  // vertex now in hand: by the phase function, and by the guided cone (0: no cone there). The
  // path scatter -> boundary -> lamp has three strategies: phase then the lamp sampled at the
  // boundary, phase then the BSDF sampled, the cone then the lamp sampled.
  struct Chain {
    float phase_pdf = 0.0f, cone_pdf = 0.0f;
    bool active() const { return cone_pdf > 0.0f; }
  };

  static float weight3(float a, float b, float c) {
    const double a2 = double(a) * a, b2 = double(b) * b, c2 = double(c) * c;
    const double sum = a2 + b2 + c2;
    return sum > 0.0 && std::isfinite(sum) ? float(a2 / sum) : 0.0f;
  }

  glm::vec3 escaped(const glm::vec3& d, bool specular, float last_pdf, const Chain& chain) const {
    const glm::vec3 le = light_radiance(d);
    if (specular || le == glm::vec3(0.0f)) return le;
    const float pl = light_pdf(d);
    if (chain.active() && pl > 0.0f)
      return le * weight3(chain.phase_pdf * last_pdf, chain.phase_pdf * pl, chain.cone_pdf * pl);
    return le * power_heuristic(last_pdf, pl);
  }

  // The guide at a scattering point x: where the lamp's light refracted into the medium comes
  // from, found by a probe towards the lamp: the boundary point y0 there, and the direction from x
  // that meets the refracted ray (travel inside towards y0). Inactive where the boundary is far
  // (transmittance below e^-12), faces away from the lamp, or is not found.
  struct Guide {
    bool active = false;
    glm::vec3 axis{0.0f};
    float cos_cone = 1.0f, pdf = 0.0f;
    float pdf_of(const glm::vec3& w) const { return active && glm::dot(w, axis) >= cos_cone ? pdf : 0.0f; }
  };

  Guide guide_at(const glm::vec3& x, float free_radius) const {
    Guide gd;
    if (!guided) return gd;
    // Every boundary point is at least free_radius away: the probe would find it too far.
    if (!(sigma_min * free_radius < 12.0f)) return gd;
    Hit y;
    if (!intersect(x, light.direction, y)) return gd;
    if (!(sigma_min * y.t < 12.0f) || !(glm::dot(light.direction, y.ns) > 0.0f)) return gd;
    glm::vec3 inward;
    if (!refract(light.direction, y.ns, 1.0f / ior, inward)) return gd;
    gd.active = true;
    gd.axis = -inward;
    gd.cos_cone = guide_cos;
    gd.pdf = 1.0f / (2.0f * kPi * (1.0f - guide_cos));
    return gd;
  }

  // A direction in the guide's cone, uniform over its solid angle (pdf gd.pdf).
  glm::vec3 sample_cone(const Guide& gd, float u1, float u2) const {
    const float ct = 1.0f - u1 * (1.0f - gd.cos_cone), st = std::sqrt(std::max(0.0f, 1.0f - ct * ct));
    glm::vec3 t, b;
    basis(gd.axis, t, b);
    return glm::normalize(st * std::cos(2.0f * kPi * u2) * t + st * std::sin(2.0f * kPi * u2) * b + ct * gd.axis);
  }
  // The guided connection's second half: from x (inside) along the cone's direction w to the
  // boundary, out through it to the lamp. `f` is the first vertex's value for w (the phase
  // function, or the boundary's reflection times its cosine) and `pdf_w` the density with which
  // that vertex itself samples w: the three ways of making the path are weighted by the power heuristic.
  glm::vec3 lamp_through_exit(const glm::vec3& x, const glm::vec3& w, float tnear, float f, float pdf_w, const Guide& gd,
                              Rng& rng) const {
    Hit y;
    if (!intersect(x, w, y, tnear) || !(glm::dot(w, y.ng) > 0.0f)) return glm::vec3(0.0f);
    const glm::vec3 tr = glm::exp(-sigma_t * y.t);
    if (!(max3(tr) > 1e-12f)) return glm::vec3(0.0f);
    const glm::vec3 wo = -w;
    glm::vec3 n = -y.ns;
    if (!(glm::dot(wo, n) > 1e-4f)) n = -y.ng;
    glm::vec3 tn, bn;
    basis(n, tn, bn);
    const glm::vec3 wo_l(glm::dot(wo, tn), glm::dot(wo, bn), std::max(glm::dot(wo, n), 1e-6f));
    glm::vec3 wl, le;
    float pl;
    if (!sample_light(rng, wl, pl, le) || !(pl > 0.0f) || !(glm::dot(wl, y.ng) > 0.0f)) return glm::vec3(0.0f);
    const glm::vec3 wi_l(glm::dot(wl, tn), glm::dot(wl, bn), glm::dot(wl, n));
    if (!(wi_l.z < 0.0f)) return glm::vec3(0.0f);
    const BsdfValue v = rough_dielectric_eval(wo_l, wi_l, alpha, ior, 1.0f);
    if (!(v.f_cos > 0.0f)) return glm::vec3(0.0f);
    if (physics.shadows && occluded(y.p + y.ng * eps, wl)) return glm::vec3(0.0f);
    const float wt = weight3(gd.pdf * pl, pdf_w * pl, pdf_w * v.pdf);
    return le * tr * pigment_at(y.uv) * (f * v.f_cos / (pl * gd.pdf) * wt);
  }
  // Strategy three: a direction from x drawn in the guide's cone, straight to the boundary, and
  // the lamp through the boundary's BSDF there; its MIS weight against the other two.
  glm::vec3 connect_guided(const glm::vec3& x, const glm::vec3& d_in, const Guide& gd, Rng& rng) const {
    const float u1 = rng.next(), u2 = rng.next();
    const glm::vec3 w = sample_cone(gd, u1, u2);
    const float pp = hg_phase(glm::dot(d_in, w), g);
    return lamp_through_exit(x, w, 0.0f, pp, pp, gd, rng);
  }
  // The same from a boundary vertex met from inside, through its reflection back into the medium
  // (wo_l, and the frame t, b, n on the medium's side): a path that reflects off the inside of the
  // surface and then leaves towards the lamp through the narrow lobe of a rough ior-1.3 boundary
  // is otherwise found only by the reflection's own direction falling in that lobe.
  glm::vec3 connect_guided_reflection(const Hit& h, const glm::vec3& wo_l, const glm::vec3& t, const glm::vec3& b,
                                      const glm::vec3& n, const Guide& gd, Rng& rng) const {
    const float u1 = rng.next(), u2 = rng.next();
    const glm::vec3 w = sample_cone(gd, u1, u2);
    if (!(glm::dot(w, h.ng) < 0.0f)) return glm::vec3(0.0f);  // back into the medium
    const glm::vec3 w_l(glm::dot(w, t), glm::dot(w, b), glm::dot(w, n));
    if (!(w_l.z > 0.0f)) return glm::vec3(0.0f);
    const BsdfValue r = rough_dielectric_eval(wo_l, w_l, alpha, ior, 1.0f);
    if (!(r.f_cos > 0.0f)) return glm::vec3(0.0f);
    return lamp_through_exit(h.p, w, leave(w, h.ng), r.f_cos, r.pdf, gd, rng);
  }

  // Transmittance from a point inside the medium to the light along w, through index-matched
  // crossings (each filtered by the pigment). 0 when something the straight ray cannot pass
  // stands in the way (a leak: no boundary found while inside).
  glm::vec3 shadow_transmittance(glm::vec3 o, const glm::vec3& w, bool inside) const {
    glm::vec3 tr(1.0f);
    float tnear = 0.0f;
    for (int k = 0; k < 256; ++k) {
      Hit h;
      if (!intersect(o, w, h, tnear)) return inside ? glm::vec3(0.0f) : tr;
      if (inside) tr *= glm::exp(-sigma_t * h.t);
      tr *= pigment_at(h.uv);
      inside = glm::dot(w, h.ng) < 0.0f;
      if (!inside && !physics.shadows) return tr;
      if (max3(tr) < 1e-30f) return glm::vec3(0.0f);
      o = h.p;
      tnear = leave(w, h.ng);
    }
    return glm::vec3(0.0f);
  }

  glm::vec3 direct_from_medium(const glm::vec3& p, const glm::vec3& d, Rng& rng) const {
    glm::vec3 wl, le;
    float pdf;
    if (!sample_light(rng, wl, pdf, le) || !(pdf > 0.0f)) return glm::vec3(0.0f);
    const glm::vec3 tr = shadow_transmittance(p, wl, true);
    if (max3(tr) <= 0.0f) return glm::vec3(0.0f);
    const float ph = hg_phase(glm::dot(d, wl), g);
    return le * tr * (ph / pdf * power_heuristic(pdf, ph));
  }

  // Next event at a rough boundary vertex: the light through the GGX BSDF (reflected when the
  // path arrived from outside, transmitted when from inside).
  glm::vec3 direct_from_surface(const Hit& h, const glm::vec3& wo_l, const glm::vec3& t, const glm::vec3& b,
                                const glm::vec3& n, bool entering, float eta_a, float eta_b,
                                const glm::vec3& pig, const Chain& chain, Rng& rng) const {
    glm::vec3 wl, le;
    float pdf;
    if (!sample_light(rng, wl, pdf, le) || !(pdf > 0.0f)) return glm::vec3(0.0f);
    if (!(glm::dot(wl, h.ng) > 0.0f)) return glm::vec3(0.0f);  // the light is outside
    const glm::vec3 wi_l(glm::dot(wl, t), glm::dot(wl, b), glm::dot(wl, n));
    if (entering ? !(wi_l.z > 0.0f) : !(wi_l.z < 0.0f)) return glm::vec3(0.0f);
    const BsdfValue v = rough_dielectric_eval(wo_l, wi_l, alpha, eta_a, eta_b);
    if (!(v.f_cos > 0.0f)) return glm::vec3(0.0f);
    if (physics.shadows && occluded(h.p + h.ng * eps, wl)) return glm::vec3(0.0f);
    const glm::vec3 filt = entering ? glm::vec3(1.0f) : pig;
    const float w = chain.active() && !entering ? weight3(chain.phase_pdf * pdf, chain.phase_pdf * v.pdf, chain.cone_pdf * pdf)
                                                : power_heuristic(pdf, v.pdf);
    return le * filt * (v.f_cos / pdf * w);
  }

  // Russian roulette at scattering and reflection events, on the throughput without the
  // radiance factor of refraction (eta_scale undoes it: it cancels between entry and exit).
  // The distance along d at which a ray leaving a surface point starts: eps off the surface.
  float leave(const glm::vec3& d, const glm::vec3& ng) const {
    return eps / std::max(std::abs(glm::dot(d, ng)), 1e-2f);
  }

  bool roulette(glm::vec3& beta, float eta_scale, Rng& rng) const {
    const float q = max3(beta) * eta_scale;
    if (!(q < 1.0f)) return true;
    if (!(q > 0.0f) || rng.next() >= q) return false;
    beta /= q;
    return true;
  }

  struct PathStats {
    uint64_t events = 0;
    bool leaked = false, cut = false;
  };

  glm::vec3 trace(glm::vec3 o, glm::vec3 d, Rng& rng, bool& hit_object, PathStats& stats) const {
    glm::vec3 L(0.0f), beta(1.0f);
    bool inside = false, specular = true, left = false;
    float last_pdf = 0.0f, eta_scale = 1.0f, tnear = 0.0f;
    Chain chain, next_chain;  // next_chain: set by a scattering vertex for the segment it starts
    float free_radius = 0.0f;  // no surface is nearer to o than this (0: unknown)
    int scatters = 0;
    hit_object = false;
    for (int ev = 0;; ++ev) {
      if (ev >= max_events) {
        stats.cut = true;
        break;
      }
      ++stats.events;
      chain = next_chain;  // valid only for the segment straight from the scattering vertex
      next_chain = {};
      // Inside a scattering medium the flight is drawn first: the channel that draws it is chosen
      // in proportion to the throughput, and its pdf is the mixture over the three (spectral MIS,
      // one-sample). A flight shorter than the distance known to be free of any surface needs no ray.
      float tf = std::numeric_limits<float>::infinity();
      glm::vec3 wsel(1.0f / 3.0f);
      const bool walk = inside && volume && scattering;
      if (walk) {
        const float bsum = beta.x + beta.y + beta.z;
        if (bsum > 0.0f && std::isfinite(bsum)) wsel = beta / bsum;
        const float uc = rng.next(), ud = rng.next();
        const int c = uc < wsel.x ? 0 : (uc < wsel.x + wsel.y ? 1 : 2);
        if (sigma_t[c] > 0.0f) tf = -std::log1p(-ud) / sigma_t[c];
      }
      Hit h;
      bool found = false;
      if (!(walk && tf < free_radius)) {
        found = (inside || !left || physics.interreflection) && intersect(o, d, h, tnear, !walk);
        tnear = 0.0f;
        free_radius = 0.0f;
        if (!inside && !found) {
          if (!hit_object) return background;
          L += beta * escaped(d, specular, last_pdf, chain);
          break;
        }
        if (inside && !found) {
          stats.leaked = true;
          break;
        }
      }
      if (walk && (!found || tf < h.t)) {  // a scattering event at o + tf d
        const glm::vec3 tr = glm::exp(-sigma_t * tf);
        const float pdf = glm::dot(wsel, sigma_t * tr);
        if (!(pdf > 0.0f)) break;
        beta *= sigma_s * tr / pdf;
        o += tf * d;
        // Any surface is at least free_radius - tf away; below a few mean free paths, ask again.
        free_radius = std::max(0.0f, free_radius - tf);
        if (free_radius < query_below * mfp) free_radius = surface_distance(o, query_limit * mfp);
        if (physics.max_scatter >= 0 && ++scatters > physics.max_scatter) break;
        if (null_boundary) L += beta * direct_from_medium(o, d, rng);
        const Guide gd = guide_at(o, free_radius);
        if (gd.active) L += beta * connect_guided(o, d, gd, rng);
        const glm::vec3 nd = hg_sample(d, g, rng.next(), rng.next());
        last_pdf = hg_phase(glm::dot(d, nd), g);
        specular = false;
        next_chain = {last_pdf, gd.pdf_of(nd)};
        d = nd;
        if (!roulette(beta, eta_scale, rng)) break;
        continue;
      }
      if (walk) {  // the flight reached the boundary
        complete_hit(o, d, h);
        const glm::vec3 tr = glm::exp(-sigma_t * h.t);
        const float pdf = glm::dot(wsel, tr);
        if (!(pdf > 0.0f)) break;
        beta *= tr / pdf;
      } else if (inside && volume) {  // absorption only: the transmittance in closed form
        beta *= glm::exp(-sigma_t * h.t);
      }
      // At the boundary. Geometry decides the side.
      hit_object = true;
      const bool entering = glm::dot(d, h.ng) < 0.0f;
      const glm::vec3 pig = pigment_at(h.uv);
      if (null_boundary) {
        beta *= pig;
        inside = entering;
        left = left || !inside;
        o = h.p;
        tnear = leave(d, h.ng);
        continue;
      }
      const float eta_a = entering ? 1.0f : ior, eta_b = entering ? ior : 1.0f;
      const glm::vec3 wo = -d;
      glm::vec3 n = entering ? h.ns : -h.ns;
      if (!(glm::dot(wo, n) > 1e-4f)) n = entering ? h.ng : -h.ng;
      glm::vec3 wi;
      bool transmitted;
      if (alpha > 0.0f) {
        glm::vec3 t, b;
        basis(n, t, b);
        const glm::vec3 wo_l(glm::dot(wo, t), glm::dot(wo, b), std::max(glm::dot(wo, n), 1e-6f));
        L += beta * direct_from_surface(h, wo_l, t, b, n, entering, eta_a, eta_b, pig, chain, rng);
        // From inside, where the lamp is behind this face: also connect through the reflection
        // and a cone around where the lamp's refracted light comes from (found by a probe).
        Guide gb;
        if (guided_reflections && !entering && glm::dot(light.direction, h.ng) < 0.0f) {
          gb = guide_at(h.p - h.ng * eps, 0.0f);
          if (gb.active) L += beta * connect_guided_reflection(h, wo_l, t, b, n, gb, rng);
        }
        BsdfSample s;
        const float uc = rng.next(), u1 = rng.next(), u2 = rng.next();
        if (!rough_dielectric_sample(wo_l, alpha, eta_a, eta_b, uc, u1, u2, s)) break;
        wi = glm::normalize(s.wi.x * t + s.wi.y * b + s.wi.z * n);
        beta *= s.weight;
        last_pdf = s.pdf;
        specular = false;
        transmitted = s.transmitted;
        if (transmitted) eta_scale *= (eta_b / eta_a) * (eta_b / eta_a);
        else if (gb.active) next_chain = {s.pdf, gb.pdf_of(wi)};  // reflection -> boundary -> lamp
      } else {
        const float F = fresnel_dielectric(glm::dot(wo, n), eta_a, eta_b);
        transmitted = rng.next() >= F && refract(wo, n, eta_a / eta_b, wi);
        if (transmitted) {
          beta *= (eta_a / eta_b) * (eta_a / eta_b);
          eta_scale *= (eta_b / eta_a) * (eta_b / eta_a);
        } else {
          wi = reflect(wo, n);
        }
        specular = true;
      }
      if (transmitted) beta *= pig;
      if (inside && transmitted && alpha > 0.0f) next_chain = chain;  // scatter -> boundary -> escape
      inside = glm::dot(wi, h.ng) < 0.0f;
      left = left || !inside;
      o = h.p;
      d = wi;
      tnear = leave(d, h.ng);
      if (!roulette(beta, eta_scale, rng)) break;
    }
    return finite_or_zero(L);
  }

  void camera_ray(int x, int y, float jx, float jy, int w, int hgt, glm::vec3& o, glm::vec3& d) const {
    const glm::vec3 fwd = glm::normalize(camera.target - camera.eye);
    const glm::vec3 right = glm::normalize(glm::cross(fwd, camera.up)), up = glm::cross(right, fwd);
    const float aspect = float(w) / float(hgt);
    const float sx = 2.0f * (float(x) + jx) / float(w) - 1.0f, sy = 1.0f - 2.0f * (float(y) + jy) / float(hgt);
    if (camera.orthographic) {
      o = camera.eye + sx * camera.ortho_half_height * aspect * right + sy * camera.ortho_half_height * up;
      d = fwd;
    } else {
      const float th = std::tan(0.5f * camera.vertical_fov_deg * kPi / 180.0f);
      o = camera.eye;
      d = glm::normalize(fwd + sx * th * aspect * right + sy * th * up);
    }
  }
};

Accumulator::Accumulator(int w, int h)
    : width(w), height(h), sum(size_t(w) * size_t(h), glm::dvec3(0.0)), sum_y2(size_t(w) * size_t(h), 0.0),
      hits(size_t(w) * size_t(h), 0.0) {}

Image Accumulator::image() const {
  Image img(width, height, 4);
  const double inv = samples > 0 ? 1.0 / samples : 0.0;
  for (size_t i = 0; i < sum.size(); ++i) {
    for (int c = 0; c < 3; ++c) img.pixels[i * 4 + size_t(c)] = float(sum[i][c] * inv);
    img.pixels[i * 4 + 3] = float(hits[i] * inv);
  }
  return img;
}

float mm_per_unit(const Mesh& mesh, float size_mm) {
  const glm::vec3 ext = compute_bounds(mesh).extent();
  const float extent = std::max(ext.x, std::max(ext.y, ext.z));
  return extent > 0.0f && std::isfinite(extent) ? size_mm / extent : 0.0f;
}

double Accumulator::noise() const {
  if (samples < 2) return std::numeric_limits<double>::infinity();
  double s2 = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < sum.size(); ++i) {
    if (hits[i] <= 0.0) continue;
    const double m = luminance(sum[i]) / samples;
    const double var = std::max(0.0, (sum_y2[i] / samples - m * m)) * samples / (samples - 1);
    s2 += var / samples;
    ++n;
  }
  return n ? std::sqrt(s2 / double(n)) : 0.0;
}

PathTracer::PathTracer(std::unique_ptr<Impl> impl, ReferenceOptions options)
    : impl_(std::move(impl)), options_(std::move(options)) {}
PathTracer::~PathTracer() = default;

Result<std::unique_ptr<PathTracer>> PathTracer::build(const ReferenceScene& scene, const ReferenceOptions& options,
                                                      const std::string& source) {
  if (!scene.mesh || scene.mesh->triangle_count() == 0) return Error::bad_input(source + ": no mesh to render");
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384)
    return Error::bad_input(source + ": image size must be 1 to 16384 pixels each way");
  if (Status s = validate_medium(scene.medium, source + ": medium"); !s) return s.error();
  if (scene.texture && !scene.mesh->has_uvs())
    return Error::bad_input(source + ": a texture is given, but the mesh has no UVs (bake it first)");
  if (scene.light.kind == Light::Kind::Environment && !scene.light.environment)
    return Error::bad_input(source + ": environment lighting without an environment");
  if (scene.light.kind == Light::Kind::Directional &&
      (!(scene.light.radius_deg > 0.0f) || !(scene.light.radius_deg <= 45.0f)))
    return Error::bad_input(source + ": the lamp's angular radius must be above 0 and at most 45 degrees");

  const Topology topo = analyze_topology(*scene.mesh, {.weld_positions = true});
  // Holes let the medium leak; edges where sheets touch (non-manifold after welding, as in some
  // scans) do not, since inside and outside follow from the crossings.
  if (topo.boundary_edges > 0) {
    std::string edges;
    for (auto [a, b] : topo.boundary_edge_sample) {
      const glm::vec3 &pa = scene.mesh->positions[a], &pb = scene.mesh->positions[b];
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s %u (%.4g, %.4g, %.4g) - %u (%.4g, %.4g, %.4g)", edges.empty() ? "" : ";", a,
                    double(pa.x), double(pa.y), double(pa.z), b, double(pb.x), double(pb.y), double(pb.z));
      edges += buf;
    }
    return Error::bad_input(source + ": a medium needs a closed mesh; this one has " +
                            std::to_string(topo.boundary_edges) + " boundary edges in " +
                            std::to_string(topo.boundary_loops) + " holes" +
                            (edges.empty() ? "" : " (boundary edges between vertices:" + edges + ")"));
  }

  auto impl = std::make_unique<Impl>();
  impl->mesh = *scene.mesh;
  if (!impl->mesh.has_normals()) compute_smooth_normals(impl->mesh);
  Result<std::unique_ptr<raytrace::RayScene>> rs = raytrace::RayScene::build(impl->mesh);
  if (!rs) return rs.error();
  impl->rays = std::move(rs).value();
  const Bounds bounds = compute_bounds(impl->mesh);
  const float mm = mm_per_unit(impl->mesh, scene.medium.size_mm);
  if (!(mm > 0.0f)) return Error::bad_input(source + ": the mesh has no extent");
  impl->eps = std::max(1e-5f * bounds.diagonal(), 1e-30f);

  Medium m = scene.medium;
  impl->physics = options.physics;
  if (!options.physics.anisotropy) {
    m.sigma_s *= 1.0f - m.g;
    m.g = 0.0f;
  }
  impl->sigma_s = m.sigma_s * mm;
  impl->sigma_t = (m.sigma_s + m.sigma_a) * mm;
  impl->volume = !m.empty();
  impl->scattering = m.sigma_s.x > 0.0f || m.sigma_s.y > 0.0f || m.sigma_s.z > 0.0f;
  impl->sigma_min = std::min(impl->sigma_t.x, std::min(impl->sigma_t.y, impl->sigma_t.z));
  impl->mfp = impl->sigma_min > 0.0f ? 1.0f / impl->sigma_min : 0.0f;
  impl->g = m.g;
  impl->ior = m.ior;
  impl->alpha = std::max(m.roughness, 0.0f);
  if (impl->alpha > 0.0f) impl->alpha = std::max(impl->alpha, 1e-3f);
  impl->null_boundary = !options.physics.boundary || m.ior == 1.0f;
  impl->light = scene.light;
  const float len = glm::length(scene.light.direction);
  impl->light.direction = len > 0.0f && std::isfinite(len) ? scene.light.direction / len : glm::vec3(0, 1, 0);
  if (scene.light.kind == Light::Kind::Environment) {
    impl->env = scene.light.environment;
    impl->env_scale = scene.light.environment_scale;
    if (!options.physics.environment_detail) {
      // The mean radiance over the sphere, from a grid of directions weighted by solid angle.
      glm::dvec3 acc(0.0);
      double wsum = 0.0;
      for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 256; ++x) {
          const float u = (float(x) + 0.5f) / 256.0f, v = (float(y) + 0.5f) / 128.0f;
          const double w = std::sin(kPi * v);
          acc += glm::dvec3(scene.light.environment->radiance(equirect_direction(u, v))) * w;
          wsum += w;
        }
      Image flat(4, 2, 3);
      for (size_t i = 0; i < 8; ++i)
        for (int c = 0; c < 3; ++c) flat.pixels[i * 3 + size_t(c)] = float(acc[c] / wsum);
      Result<textures::EnvironmentSampler> es = textures::EnvironmentSampler::make(flat, "mean environment");
      if (!es) return es.error();
      impl->mean_environment = std::make_unique<textures::EnvironmentSampler>(std::move(es).value());
      impl->env = impl->mean_environment.get();
    }
  } else {
    const float r = scene.light.radius_deg * kPi / 180.0f;
    impl->cos_radius = std::cos(r);
    impl->cone_pdf = 1.0f / (2.0f * kPi * (1.0f - impl->cos_radius));
    const float s = std::sin(r);
    impl->lamp_radiance = scene.light.irradiance / (kPi * s * s);
  }
  if (scene.texture) {
    const Image& t = *scene.texture;
    impl->tex_w = t.width;
    impl->tex_h = t.height;
    impl->pigment.resize(size_t(t.width) * size_t(t.height));
    for (int y = 0; y < t.height; ++y)
      for (int x = 0; x < t.width; ++x) {
        glm::vec3 c;
        for (int k = 0; k < 3; ++k) c[k] = t.at(x, y, std::min(k, t.channels - 1));
        for (int k = 0; k < 3; ++k)
          c[k] = std::sqrt(std::clamp(srgb_decode(std::isfinite(c[k]) ? c[k] : 1.0f), 0.0f, 1.0f));
        impl->pigment[size_t(y) * size_t(t.width) + size_t(x)] = c;
      }
  }
  impl->guided = options.guide && impl->volume && impl->scattering && !impl->null_boundary && impl->alpha > 0.0f &&
                 scene.light.kind == Light::Kind::Directional;
  impl->guided_reflections = impl->guided && options.guide_reflections;
  impl->guide_cos = std::cos(std::clamp(1.5f * impl->alpha, 0.05f, 1.0f));
  impl->camera = scene.camera;
  impl->background = scene.background;
  impl->max_events = std::max(1, options.max_events);
  return std::unique_ptr<PathTracer>(new PathTracer(std::move(impl), options));
}

glm::vec3 PathTracer::trace_path(const glm::vec3& o, const glm::vec3& d, uint64_t stream, bool& hit_object) const {
  Rng rng{mix64(options_.seed * kGoldenGamma ^ mix64(stream))};
  Impl::PathStats st;
  return impl_->trace(o, glm::normalize(d), rng, hit_object, st);
}

Status PathTracer::render(Accumulator& acc, int first, int count, const Control& control) {
  const int w = options_.width, h = options_.height;
  if (acc.width != w || acc.height != h) acc = Accumulator(w, h);
  if (count < 1) return Error::bad_input("reference: the number of samples must be at least 1");
  const Accumulator before = control.cancel ? acc : Accumulator();
  const int threads = thread_count(options_.threads);
  std::atomic<int> next{0}, done{0};
  std::atomic<uint64_t> events{0}, leaks{0}, cut{0};
  std::atomic<bool> stopped{false};
  std::mutex m;
  const Impl& im = *impl_;
  auto work = [&]() {
    for (int y; (y = next.fetch_add(1)) < h;) {
      if (control.cancel && control.cancel->load()) {
        stopped = true;
        return;
      }
      uint64_t ev = 0, lk = 0, ct = 0;
      for (int x = 0; x < w; ++x) {
        const size_t p = size_t(y) * size_t(w) + size_t(x);
        glm::dvec3 s(0.0);
        double y2 = 0.0, hits = 0.0;
        const uint64_t ps = mix64((options_.seed + 7) * kGoldenGamma ^ mix64(p));
        const uint32_t pixel_seed1 = uint32_t(ps), pixel_seed2 = uint32_t(ps >> 32);
        for (int k = first; k < first + count; ++k) {
          Rng rng{mix64((options_.seed + 1) * kGoldenGamma ^ mix64(p * 0x100000001b3ull + uint64_t(k)))};
          // The position in the pixel: Owen-scrambled Sobol, so that every power-of-two run of a
          // pixel's samples is stratified over it (silhouettes and the glints on them converge
          // faster than with independent positions); the path's other numbers come from its stream.
          float jx, jy;
          owen_sobol_2d(uint32_t(k), pixel_seed1, pixel_seed2, jx, jy);
          glm::vec3 o, d;
          im.camera_ray(x, y, jx, jy, w, h, o, d);
          bool hit = false;
          Impl::PathStats st;
          const glm::vec3 L = im.trace(o, d, rng, hit, st);
          ev += st.events;
          lk += st.leaked;
          ct += st.cut;
          s += glm::dvec3(L);
          const double yl = luminance(glm::dvec3(L));
          y2 += yl * yl;
          hits += hit ? 1.0 : 0.0;
        }
        acc.sum[p] += s;
        acc.sum_y2[p] += y2;
        acc.hits[p] += hits;
      }
      events += ev;
      leaks += lk;
      cut += ct;
      const int dn = done.fetch_add(1) + 1;
      if (control.progress) {
        std::lock_guard<std::mutex> lock(m);
        control.progress(double(dn) / h);
      }
    }
  };
  run_workers(threads, work);
  if (stopped) {
    acc = before;
    return Error::runtime("reference: cancelled");
  }
  acc.samples += count;
  acc.events += events;
  acc.leaks += leaks;
  acc.cut += cut;
  return {};
}

}  // namespace lucent::pathtrace
