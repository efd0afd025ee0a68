#include "bake/ao_integrator.h"
#include "bake/texels.h"
#include "core/parallel.h"

#include "raytrace/embree_scene.h"
#include "raytrace/sampling.h"
#include "core/hash.h"
#include "core/sobol.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <cmath>
#include <mutex>

#include <glm/geometric.hpp>

namespace lucent::bake {

using raytrace::basis;
using raytrace::cosine_direction;
using raytrace::occlusion_ray;
using raytrace::set_ray;

namespace {

// sin(2 pi u) for u in [0, 2), to about 4e-6: the angle folded into [-pi/2, pi/2], then the
// Taylor polynomial to x^9 (no calls and no branches, so the packet loop vectorises).
inline float sin_turns(float u) {
  float v = u - float(int(u + 0.5f));                      // [-1/2, 1/2]
  v = std::copysign(0.25f - std::abs(std::abs(v) - 0.25f), v);  // sin(pi - x) = sin(x): [-1/4, 1/4]
  const float x = 6.2831853f * v, x2 = x * x;
  return x * (1.0f + x2 * (-1.0f / 6 + x2 * (1.0f / 120 + x2 * (-1.0f / 5040 + x2 * (1.0f / 362880)))));
}

// The 16 cosine-weighted directions of samples s0 .. s0 + 15 (s0 a multiple of 16) of the point
// with seeds seed1, seed2 and basis (t, b, n). Built for AVX2 as well where the CPU has it (the
// integer hashes vectorise there), chosen at load time; the results are the same bit for bit.
// The cell of a direction in a kGrid x kGrid grid over the tangent disk, from its tangent-plane
// coordinates (c, s) in [-1, 1].
constexpr int kGrid = 16;
inline int disk_cell(float c, float s) {
  const int cx = std::min(kGrid - 1, int((c + 1.0f) * (0.5f * kGrid))), cy = std::min(kGrid - 1, int((s + 1.0f) * (0.5f * kGrid)));
  return cy * kGrid + cx;
}
// cell[k] is the disk cell of direction k.
__attribute__((target_clones("avx2", "default")))
void packet_directions(uint32_t s0, uint32_t seed1, uint32_t seed2, const uint32_t* lane_sobol2, const float* t,
                       const float* b, const float* n, float* __restrict dx, float* __restrict dy, float* __restrict dz,
                       uint8_t* __restrict cell) {
  const uint32_t base2 = reverse_bits(sobol2(s0));
  float u1[16], u2[16];
  for (int k = 0; k < 16; ++k) {
    // Both dimensions scrambled in reversed form: dimension 1 reversed is the index itself.
    const uint32_t a = owen_of_reversed(s0 ^ uint32_t(k), seed1);
    const uint32_t c = owen_of_reversed(base2 ^ lane_sobol2[k], seed2);
    u1[k] = unit_from_bits(a);
    u2[k] = unit_from_bits(c);
  }
  for (int k = 0; k < 16; ++k) {  // no branches, no calls: vectorised
    // Cosine-weighted: radius sqrt(u1) in the tangent plane, height sqrt(1 - u1).
    const float r = std::sqrt(u1[k]), z = std::sqrt(1.0f - u1[k]);
    const float c = r * sin_turns(u2[k] + 0.25f), sn = r * sin_turns(u2[k]);
    dx[k] = c * t[0] + sn * b[0] + z * n[0];
    dy[k] = c * t[1] + sn * b[1] + z * n[1];
    dz[k] = c * t[2] + sn * b[2] + z * n[2];
    cell[k] = uint8_t(disk_cell(c, sn));
  }
}

// The position of each cell of the tangent-disk grid along a Hilbert curve through it: directions
// sorted by it come in packets of 16 that point into one small patch of the hemisphere.
struct HilbertOrder {
  uint8_t rank[kGrid * kGrid];
  HilbertOrder() {
    for (int cy = 0; cy < kGrid; ++cy)
      for (int cx = 0; cx < kGrid; ++cx) {
        int x = cx, y = cy, d = 0;
        for (int q = kGrid / 2; q > 0; q /= 2) {
          const int rx = (x & q) ? 1 : 0, ry = (y & q) ? 1 : 0;
          d += q * q * ((3 * rx) ^ ry);
          if (ry == 0) {
            if (rx == 1) {
              x = q - 1 - x;
              y = q - 1 - y;
            }
            std::swap(x, y);
          }
        }
        rank[cy * kGrid + cx] = uint8_t(d);
      }
  }
};
const HilbertOrder kHilbert;

// A thread's buffers for one block of a point's samples.
// A footprint packet's origin and basis.
struct Frame {
  glm::vec3 origin, t, b, n;
};
struct Block {
  std::vector<float> x, y, z, sx, sy, sz;
  std::vector<uint8_t> cell;
  std::vector<uint16_t> owner, sowner;  // with footprints: each sample's packet in the block
  std::vector<Frame> frames;            // with footprints: per packet of the block
  void reserve(size_t n) {
    for (auto* v : {&x, &y, &z, &sx, &sy, &sz}) v->resize(n);
    cell.resize(n);
    owner.resize(n);
    sowner.resize(n);
    frames.resize((n + 15) / 16);
  }
};
constexpr int kBlock = 4096;  // samples sorted together at most

}  // namespace

Result<std::vector<float>> ambient_occlusion(const raytrace::RayScene& rs, const std::vector<glm::vec3>& points,
                                             const std::vector<glm::vec3>& normals, const AoOptions& o) {
  if (points.size() != normals.size()) return Error::runtime("ambient_occlusion: points and normals differ in number");
  if (o.samples < 1 || o.samples > (1 << 20)) return Error::bad_input("the AO sample count must be 1 to 1048576");
  if (!(o.max_distance >= 0.0f)) return Error::bad_input("the AO rays' maximum distance must not be negative");
  const bool footprint = o.footprint != nullptr;
  if (footprint) {
    if (!o.footprint_mesh || o.footprint->tri_begin.size() != o.footprint->texel.size() + 1)
      return Error::runtime("ambient_occlusion: footprint integration needs the mesh and the texels' footprints");
    if (o.adaptive_tolerance > 0.0f)
      return Error::bad_input("adaptive AO sampling works on point samples only (--ao-sampling point)");
    const size_t texels = o.footprint->texel.size();
    if (o.footprint_index ? o.footprint_index->size() != points.size() : texels != points.size())
      return Error::runtime("ambient_occlusion: the footprints do not match the points");
    if (o.footprint_index)
      for (size_t j : *o.footprint_index)
        if (j >= texels) return Error::runtime("ambient_occlusion: a footprint index is out of range");
  }
  std::vector<float> ao(points.size(), 0.0f);
  RTCScene scene = o.ignore_backfaces ? rs.impl().scene_front : rs.impl().scene;
  const float eps = 1e-5f * rs.diagonal();  // the offset scales with the mesh
  const float tfar = o.max_distance > 0.0f ? o.max_distance * rs.diagonal() : std::numeric_limits<float>::infinity();
  const int threads = thread_count(o.threads);
  std::atomic<size_t> next{0}, done{0};
  std::mutex progress_mutex;
  constexpr size_t kChunk = 256;
  std::atomic<size_t> total_rays{0};
  uint32_t lane_sobol2[16];  // lane k's part of the second dimension, reversed
  for (uint32_t k = 0; k < 16; ++k) lane_sobol2[k] = reverse_bits(sobol2(k));
  auto work = [&]() {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay16 rays;
    int valid[16];
    Block blk;
    blk.reserve(size_t(std::min(kBlock, (o.samples + 15) / 16 * 16)));
    // Samples [s0, s1) of a point (s0 a multiple of 16): their directions, then, when sorting,
    // ordered by cell along the Hilbert curve (a counting sort), traced in packets of 16. Returns
    // how many are open; the order does not change the count.
    // With a footprint (`texel` >= 0) the directions are made in tangent space and each packet of
    // 16 consecutive samples gets its own footprint point and basis (position sequence seeds
    // seed3, seed4; state in `fp`): a point sees a whole stratified block of the direction
    // sequence, as an unsorted point would. Sorting then only reorders rays, each keeping its
    // packet's origin and basis, so the count is the same as in sequence order. `traced`
    // receives the rays cast.
    static const glm::vec3 kX(1, 0, 0), kY(0, 1, 0), kZ(0, 0, 1);
    constexpr int kMaxTries = 256;
    struct FootprintState {
      uint32_t next = 0;         // the next index of the position sequence
      std::vector<Frame> found;  // the points found so far
      size_t reuse = 0;
      void reset() { next = 0, found.clear(), reuse = 0; }
    } fp;
    auto trace = [&](int s0, int s1, uint32_t seed1, uint32_t seed2, const glm::vec3& origin, const glm::vec3& t,
                     const glm::vec3& bt, const glm::vec3& n, int64_t texel, uint32_t seed3, uint32_t seed4, int& traced) {
      const bool local = texel >= 0;
      int m = s1 - s0;
      for (int p = 0; p < m; p += 16)
        packet_directions(uint32_t(s0 + p), seed1, seed2, lane_sobol2, local ? &kX.x : &t.x, local ? &kY.x : &bt.x,
                          local ? &kZ.x : &n.x, &blk.x[p], &blk.y[p], &blk.z[p], &blk.cell[p]);
      if (local) {
        // Each packet's footprint point: the next point of the texel's position sequence that
        // lies on the surface (rejection: a partly covered texel still gets all its samples, on
        // the part it covers). After kMaxTries misses in a row the points found so far are reused
        // in turn, or the texel's own point where none was found.
        for (int p = 0, q = 0; p < m; p += 16, ++q) {
          Frame& f = blk.frames[size_t(q)];
          bool found = false;
          for (int tries = 0; tries < kMaxTries && !found; ++tries, ++fp.next) {
            float u, v;
            owen_sobol_2d(fp.next, seed3, seed4, u, v);
            glm::vec3 at, nk;
            if (!footprint_point(*o.footprint_mesh, *o.footprint, size_t(texel), u, v, at, nk)) continue;
            basis(nk, f.t, f.b);
            f.n = nk;
            f.origin = at + nk * eps;
            found = true;
          }
          if (found) fp.found.push_back(f);
          else if (!fp.found.empty()) f = fp.found[fp.reuse++ % fp.found.size()];
          else f = Frame{origin, t, bt, n};
          for (int j = p; j < std::min(m, p + 16); ++j) blk.owner[j] = uint16_t(q);
        }
      }
      const float *px = blk.x.data(), *py = blk.y.data(), *pz = blk.z.data();
      const uint16_t* owner = blk.owner.data();
      if (o.sort_directions && m > 16) {
        int start[kGrid * kGrid + 1] = {};
        for (int k = 0; k < m; ++k) {
          blk.cell[k] = kHilbert.rank[blk.cell[k]];  // from here on, the place along the curve
          ++start[blk.cell[k] + 1];
        }
        for (int c = 0; c < kGrid * kGrid; ++c) start[c + 1] += start[c];
        for (int k = 0; k < m; ++k) {
          const int d = start[blk.cell[k]]++;
          blk.sx[d] = blk.x[k];
          blk.sy[d] = blk.y[k];
          blk.sz[d] = blk.z[k];
          if (local) blk.sowner[d] = blk.owner[k];
        }
        px = blk.sx.data(), py = blk.sy.data(), pz = blk.sz.data(), owner = blk.sowner.data();
      }
      int open = 0;
      for (int p = 0; p < m; p += 16) {
        const int count = std::min(16, m - p);
        for (int k = 0; k < 16; ++k) {
          const int q = p + std::min(k, count - 1);  // lanes past the end repeat the last ray, masked off
          valid[k] = k < count ? -1 : 0;
          if (local) {
            const Frame& f = blk.frames[owner[q]];
            set_ray(rays, k, f.origin, px[q] * f.t + py[q] * f.b + pz[q] * f.n, tfar);
          } else {
            set_ray(rays, k, origin, glm::vec3(px[q], py[q], pz[q]), tfar);
          }
        }
        rtcOccluded16(valid, scene, &ctx, &rays);
        for (int k = 0; k < count; ++k) open += rays.tfar[k] >= 0.0f ? 1 : 0;  // -inf when occluded
      }
      traced = m;
      return open;
    };
    size_t local_rays = 0;
    for (size_t begin; (begin = next.fetch_add(kChunk)) < points.size();) {
      if (o.cancel && o.cancel->load()) break;
      const size_t end = std::min(points.size(), begin + kChunk);
      for (size_t i = begin; i < end; ++i) {
        glm::vec3 n = normals[i];
        const float nl = glm::length(n);
        n = nl > 0.0f && std::isfinite(nl) ? n / nl : glm::vec3(0, 0, 1);
        glm::vec3 t, bt;
        basis(n, t, bt);
        const glm::vec3 origin = points[i] + n * eps;
        // A 2-D Sobol (0,2)-sequence, Owen-scrambled per point with seeds hashed from the seed and
        // the point's index: stratified at every power of two along a point's samples,
        // decorrelated across points. Sample s0 + k of a packet (s0 a multiple of 16) is the XOR of
        // the packet's base and lane k's part, since both dimensions are linear in the index.
        const uint64_t h = mix64(o.seed * kGoldenGamma + i);
        const uint32_t seed1 = uint32_t(h), seed2 = uint32_t(h >> 32);
        const uint64_t h2 = footprint ? mix64(h ^ 0x5851f42d4c957f2dull) : 0;
        const int64_t texel = footprint ? int64_t(o.footprint_index ? (*o.footprint_index)[i] : i) : -1;
        int open = 0, taken = 0, cast = 0;
        fp.reset();
        const bool adaptive = o.adaptive_tolerance > 0.0f;
        int check = o.samples + 1;  // the sample count of the next convergence test
        if (adaptive)
          for (check = 32; check < o.adaptive_min;) check *= 2;  // a power of two: tests fall on packet ends
        int open_at_half = 0, half = 0;
        while (taken < o.samples) {
          // A block ends at the next convergence test, at kBlock samples, or at the last sample.
          const int test_at = !adaptive ? o.samples : half == 0 ? check / 2 : check;
          const int stop = std::min({o.samples, taken + kBlock, test_at});
          int traced = 0;
          open += trace(taken, stop, seed1, seed2, origin, t, bt, n, texel, uint32_t(h2), uint32_t(h2 >> 32), traced);
          cast += traced;
          taken = stop;
          if (!adaptive) continue;
          if (half == 0 && taken == check / 2) {
            open_at_half = open;
            half = taken;
          } else if (taken == check) {  // a doubling: compare with the estimate at half the samples
            if (std::abs(double(open) / taken - double(open_at_half) / half) <= o.adaptive_tolerance) break;
            open_at_half = open;
            half = taken;
            check *= 2;
          }
        }

        ao[i] = cast > 0 ? float(open) / float(cast) : 0.0f;
        local_rays += size_t(cast);
      }
      const size_t d = done.fetch_add(end - begin) + (end - begin);
      if (o.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        o.progress(d, points.size());
      }
    }
    total_rays += local_rays;
  };
  run_workers(threads, work);
  if (o.rays_cast) *o.rays_cast = total_rays;
  if (o.cancel && o.cancel->load()) return Error::runtime("cancelled");
  return ao;
}

double raw_occlusion_rays_per_second(const raytrace::RayScene& rs, const std::vector<glm::vec3>& points,
                                     const std::vector<glm::vec3>& normals, size_t rays, int threads, int rays_per_point) {
  if (points.empty() || rays == 0 || rays_per_point < 1) return 0.0;
  // Cosine-weighted rays, drawn beforehand so that only Embree is timed: `rays_per_point` from each
  // of a subset of the points spread evenly along their order (the integrator's surface order),
  // sorted by direction as the integrator sorts its packets.
  const size_t per = size_t(rays_per_point);
  const size_t streams = (rays + per - 1) / per;
  std::vector<RTCRay> batch(streams * per);
  std::vector<std::pair<int, RTCRay>> stream(per);
  const float eps = 1e-5f * rs.diagonal();
  for (size_t p = 0; p < streams; ++p) {
    const size_t i = streams > points.size() ? p % points.size() : p * points.size() / streams;
    glm::vec3 n = normals[i];
    n = glm::length(n) > 0 ? glm::normalize(n) : glm::vec3(0, 0, 1);
    glm::vec3 t, bt;
    basis(n, t, bt);
    const glm::vec3 o = points[i] + n * eps;
    for (size_t k = 0; k < per; ++k) {
      const uint64_t h = mix64(p * per + k + 1);
      const double u1 = double(h >> 40) * 0x1.0p-24, u2 = double((h >> 16) & 0xffffff) * 0x1.0p-24;
      const glm::vec3 d = cosine_direction(u1, u2, t, bt, n);
      stream[k] = {kHilbert.rank[disk_cell(glm::dot(d, t), glm::dot(d, bt))], occlusion_ray(o, d, std::numeric_limits<float>::infinity())};
    }
    std::stable_sort(stream.begin(), stream.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t k = 0; k < per; ++k) batch[p * per + k] = stream[k].second;
  }
  const int nthreads = thread_count(threads);
  // Each point's rays as one stream (rtcOccluded1M), or in packets of 16 (rtcOccluded16) as the
  // integrator traces them: the faster of the two is the ceiling.
  auto rays_per_second = [&](bool packets) {
    for (RTCRay& r : batch) r.tfar = std::numeric_limits<float>::infinity();
    std::atomic<size_t> next{0};
    const auto t0 = std::chrono::steady_clock::now();
    auto work = [&]() {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      RTCRay16 packet;
      int valid[16];
      for (size_t p; (p = next.fetch_add(16)) < streams;)
        for (size_t q = p; q < std::min(streams, p + 16); ++q) {
          if (!packets) {
            rtcOccluded1M(rs.impl().scene, &ctx, &batch[q * per], unsigned(per), sizeof(RTCRay));
            continue;
          }
          for (size_t k0 = 0; k0 < per; k0 += 16) {
            const size_t count = std::min<size_t>(16, per - k0);
            for (size_t k = 0; k < 16; ++k) {
              const RTCRay& r = batch[q * per + k0 + std::min(k, count - 1)];
              valid[k] = k < count ? -1 : 0;
              set_ray(packet, int(k), {r.org_x, r.org_y, r.org_z}, {r.dir_x, r.dir_y, r.dir_z}, r.tfar);
            }
            rtcOccluded16(valid, rs.impl().scene, &ctx, &packet);
          }
        }
    };
    run_workers(nthreads, work);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return double(streams * per) / std::max(s, 1e-9);
  };
  return std::max(rays_per_second(false), rays_per_second(true));
}

}  // namespace lucent::bake
