#include "bake/atlas.h"
#include "core/topology.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "bake/texels.h"

namespace lucent::bake {

namespace {

double uv_area2(const Mesh& m, size_t t) {  // twice the signed UV area
  const glm::dvec2 a = m.uvs[m.indices[3 * t]], b = m.uvs[m.indices[3 * t + 1]], c = m.uvs[m.indices[3 * t + 2]];
  return (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
}

// Calls f(texel index) for every texel centre strictly inside the triangle v (pixel space, rows
// from the top) on a w x h grid: a centre on an edge shared by two triangles is no overlap.
template <class F>
void for_each_centre_in(const glm::dvec2 v[3], int w, int h, F&& f) {
  const double den = (v[1].y - v[2].y) * (v[0].x - v[2].x) + (v[2].x - v[1].x) * (v[0].y - v[2].y);
  if (std::abs(den) < 1e-300) return;
  const int x0 = std::max(0, int(std::floor(std::min({v[0].x, v[1].x, v[2].x})))),
            x1 = std::min(w - 1, int(std::floor(std::max({v[0].x, v[1].x, v[2].x}))));
  const int y0 = std::max(0, int(std::floor(std::min({v[0].y, v[1].y, v[2].y})))),
            y1 = std::min(h - 1, int(std::floor(std::max({v[0].y, v[1].y, v[2].y}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const double a = ((v[1].y - v[2].y) * (px - v[2].x) + (v[2].x - v[1].x) * (py - v[2].y)) / den;
      const double b = ((v[2].y - v[0].y) * (px - v[2].x) + (v[0].x - v[2].x) * (py - v[2].y)) / den;
      if (a <= 0 || b <= 0 || a + b >= 1) continue;
      f(size_t(y) * size_t(w) + size_t(x));
    }
}

// The same on the res x res texture.
template <class F>
void for_each_centre(const glm::dvec2 v[3], int res, F&& f) {
  for_each_centre_in(v, res, res, std::forward<F>(f));
}

struct Chart {
  std::vector<uint32_t> faces;
  glm::dvec3 axis{0.0};
  std::vector<glm::dvec2> corner;  // per face corner, in world units, rotated to the tightest box
  glm::dvec2 lo{0.0}, hi{0.0};
  glm::dvec2 offset{0.0};          // where packing put it, in texels
  double cos_max = 0.0;            // the cone it was grown with
};


double chart_area(const Chart& c) {  // of the flattened chart, in world units squared
  double a = 0;
  for (size_t i = 0; i + 2 < c.corner.size(); i += 3) {
    const glm::dvec2 e1 = c.corner[i + 1] - c.corner[i], e2 = c.corner[i + 2] - c.corner[i];
    a += 0.5 * std::abs(e1.x * e2.y - e1.y * e2.x);
  }
  return a;
}

// Does the unit square [x, x+1] x [y, y+1] meet the triangle v? (Separating axes: the square's
// two and the triangle's three edge normals.)
bool square_meets_triangle(const glm::dvec2 v[3], double x, double y) {
  const double lo_x = std::min({v[0].x, v[1].x, v[2].x}), hi_x = std::max({v[0].x, v[1].x, v[2].x});
  const double lo_y = std::min({v[0].y, v[1].y, v[2].y}), hi_y = std::max({v[0].y, v[1].y, v[2].y});
  if (hi_x < x || lo_x > x + 1 || hi_y < y || lo_y > y + 1) return false;
  const glm::dvec2 c(x + 0.5, y + 0.5);
  for (int k = 0; k < 3; ++k) {
    const glm::dvec2 e = v[(k + 1) % 3] - v[k], n(-e.y, e.x);
    double t0 = glm::dot(n, v[0]), t1 = t0;
    for (int j = 1; j < 3; ++j) {
      const double t = glm::dot(n, v[j]);
      t0 = std::min(t0, t);
      t1 = std::max(t1, t);
    }
    const double sc = glm::dot(n, c), r = 0.5 * (std::abs(n.x) + std::abs(n.y));
    if (sc + r < t0 || sc - r > t1) return false;
  }
  return true;
}

// A chart's texels at a scale: every texel its triangles touch (conservative), as row spans, and
// the same grown by the gutter (what the chart reserves around itself).
struct Footprint {
  int w = 0, h = 0, cells = 0, reserved_cells = 0;
  struct Span {
    int row, x0, x1;  // inclusive
  };
  std::vector<Span> spans, reserved;  // reserved: relative to (-gutter, -gutter)
};

// A chart's texel coordinates at scale s: from its low corner, one texel in, so that the texels
// that touch its low edges (the bake rasterises them too) are part of its footprint.
glm::dvec2 chart_texel(const Chart& c, const glm::dvec2& corner, double s) { return (corner - c.lo) * s + glm::dvec2(1.0); }

Footprint make_footprint(const Chart& c, double s, int g) {
  Footprint f;
  f.w = int(std::ceil((c.hi.x - c.lo.x) * s)) + 2;
  f.h = int(std::ceil((c.hi.y - c.lo.y) * s)) + 2;
  std::vector<uint8_t> m(size_t(f.w) * size_t(f.h), 0);
  for (size_t i = 0; i + 2 < c.corner.size(); i += 3) {
    glm::dvec2 v[3];
    for (int k = 0; k < 3; ++k) v[k] = chart_texel(c, c.corner[i + size_t(k)], s);
    // From the texel before the lowest corner's: a corner on a texel border touches both.
    const int x0 = std::max(0, int(std::floor(std::min({v[0].x, v[1].x, v[2].x}))) - 1),
              x1 = std::min(f.w - 1, int(std::floor(std::max({v[0].x, v[1].x, v[2].x}))));
    const int y0 = std::max(0, int(std::floor(std::min({v[0].y, v[1].y, v[2].y}))) - 1),
              y1 = std::min(f.h - 1, int(std::floor(std::max({v[0].y, v[1].y, v[2].y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        if (!m[size_t(y) * size_t(f.w) + size_t(x)] && square_meets_triangle(v, x, y)) m[size_t(y) * size_t(f.w) + size_t(x)] = 1;
  }
  auto spans_of = [](const std::vector<uint8_t>& grid, int w, int h, std::vector<Footprint::Span>& out) {
    int cells = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w;) {
        if (!grid[size_t(y) * size_t(w) + size_t(x)]) {
          ++x;
          continue;
        }
        const int a = x;
        while (x < w && grid[size_t(y) * size_t(w) + size_t(x)]) ++x;
        out.push_back({y, a, x - 1});
        cells += x - a;
      }
    return cells;
  };
  f.cells = spans_of(m, f.w, f.h, f.spans);
  // Grown by g in x, then in y (a square neighbourhood).
  const int W = f.w + 2 * g, H = f.h + 2 * g;
  std::vector<uint8_t> gx(size_t(W) * size_t(f.h), 0), gr(size_t(W) * size_t(H), 0);
  for (const Footprint::Span& sp : f.spans)
    for (int x = sp.x0; x <= sp.x1 + 2 * g; ++x) gx[size_t(sp.row) * size_t(W) + size_t(x)] = 1;
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < W; ++x)
      if (gx[size_t(y) * size_t(W) + size_t(x)])
        for (int yy = y; yy <= y + 2 * g; ++yy) gr[size_t(yy) * size_t(W) + size_t(x)] = 1;
  f.reserved_cells = spans_of(gr, W, H, f.reserved);
  return f;
}

// First-fit raster packing: charts largest first, each at the lowest row, then the leftmost
// column, where its texels meet no texel another chart reserved. A table of free runs (free cells
// to the right of each cell) makes each span's test O(1) and lets the search jump past obstacles.
bool raster_pack(std::vector<Chart>& charts, double s, int res, int g) {
  std::vector<Footprint> fp(charts.size());
  for (size_t i = 0; i < charts.size(); ++i) {
    fp[i] = make_footprint(charts[i], s, g);
    if (fp[i].w > res || fp[i].h > res) return false;
  }
  std::vector<size_t> order(charts.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return fp[a].cells != fp[b].cells ? fp[a].cells > fp[b].cells : fp[a].h > fp[b].h;
  });
  const size_t n = size_t(res);
  std::vector<uint8_t> occ(n * n, 0);
  std::vector<int32_t> run(n * n);
  std::vector<int32_t> row_max(n, res);
  for (size_t y = 0; y < n; ++y)
    for (size_t x = 0; x < n; ++x) run[y * n + x] = int32_t(n - x);
  auto refresh_row = [&](size_t y) {
    int32_t r = 0, best = 0;
    for (size_t x = n; x-- > 0;) {
      r = occ[y * n + x] ? 0 : r + 1;
      run[y * n + x] = r;
      best = std::max(best, r);
    }
    row_max[y] = best;
  };
  int cursor_y = 0, cursor_h = res + 1;
  for (size_t idx : order) {
    const Footprint& f = fp[idx];
    // The widest span decides quickly which rows cannot take the chart.
    size_t widest = 0;
    for (size_t k = 1; k < f.spans.size(); ++k)
      if (f.spans[k].x1 - f.spans[k].x0 > f.spans[widest].x1 - f.spans[widest].x0) widest = k;
    bool placed = false;
    int px = 0, py = 0;
    // A cursor: charts of about the same height go on from where the last one was placed (the
    // rows above are full for them); it returns to the top whenever the height has halved.
    if (f.h * 2 < cursor_h) {
      cursor_y = 0;
      cursor_h = f.h;
    }
    auto try_row = [&](int oy) {
      if (!f.spans.empty()) {
        const Footprint::Span& w = f.spans[widest];
        if (row_max[size_t(oy + w.row)] < w.x1 - w.x0 + 1) return false;
        for (const Footprint::Span& sp : f.spans)  // every row it needs has a run long enough somewhere
          if (row_max[size_t(oy + sp.row)] < sp.x1 - sp.x0 + 1) return false;
      }
      for (int ox = 0; ox + f.w <= res;) {
        bool ok = true;
        for (const Footprint::Span& sp : f.spans) {
          const int32_t r = run[size_t(oy + sp.row) * n + size_t(ox + sp.x0)];
          if (r < sp.x1 - sp.x0 + 1) {
            ok = false;
            const int blocked = ox + sp.x0 + r;  // the first taken cell under this span
            ox = blocked - sp.x0 + 1;
            break;
          }
        }
        if (ok) {
          px = ox;
          py = oy;
          return true;
        }
      }
      return false;
    };
    const int start = std::min(cursor_y, std::max(0, res - f.h));
    for (int oy = start; oy + f.h <= res && !placed; ++oy) placed = try_row(oy);
    for (int oy = 0; oy < start && !placed; ++oy) placed = try_row(oy);
    if (placed) cursor_y = py;
    if (!placed) return false;
    charts[idx].offset = {double(px), double(py)};
    std::vector<uint8_t> touched(n, 0);
    for (const Footprint::Span& sp : f.reserved) {
      const int y = py - g + sp.row;
      if (y < 0 || y >= res) continue;
      const int x0 = std::max(0, px - g + sp.x0), x1 = std::min(res - 1, px - g + sp.x1);
      for (int x = x0; x <= x1; ++x) occ[size_t(y) * n + size_t(x)] = 1;
      touched[size_t(y)] = 1;
    }
    for (size_t y = 0; y < n; ++y)
      if (touched[y]) refresh_row(y);
  }
  return true;
}
}  // namespace

Status check_uvs(const Mesh& mesh, int res) {
  if (!mesh.has_uvs()) return Error::bad_input("the mesh has no UVs");
  for (size_t i = 0; i < mesh.uvs.size(); ++i) {
    const glm::vec2 uv = mesh.uvs[i];
    if (!(uv.x >= 0 && uv.x <= 1 && uv.y >= 0 && uv.y <= 1))
      return Error::bad_input("UV of vertex " + std::to_string(i) + " lies outside [0, 1]");
  }
  size_t pos = 0, neg = 0;
  // A triangle of zero UV area (a sliver flattened to a line) has no winding to be flipped.
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const double a = uv_area2(mesh, t);
    if (a > 0) ++pos;
    else if (a < 0) ++neg;
  }
  if (pos && neg) return Error::bad_input(std::to_string(std::min(pos, neg)) + " triangles are flipped in UV space");
  // Overlaps: a texel centre inside two triangles (one pass, a counter per texel).
  std::vector<uint8_t> hits(size_t(res) * size_t(res), 0);
  size_t overlaps = 0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    glm::dvec2 v[3];
    for (int k = 0; k < 3; ++k) {
      const glm::vec2 uv = mesh.uvs[mesh.indices[3 * t + size_t(k)]];
      v[k] = glm::dvec2(uv.x * res, (1.0 - uv.y) * res);
    }
    for_each_centre(v, res, [&](size_t id) {
      if (hits[id]++) ++overlaps;
    });
  }
  if (overlaps) return Error::bad_input(std::to_string(overlaps) + " texels are covered by two triangles (overlapping UVs)");
  return {};
}

Result<AtlasReport> make_atlas(Mesh& mesh, const AtlasOptions& o) {
  AtlasReport rep;
  if (mesh.has_uvs() && check_uvs(mesh, std::min(o.resolution, 1024)).ok()) {
    rep.kept_own_uvs = true;
    if (!mesh.has_normals()) compute_smooth_normals(mesh);
    rep.utilization = double(rasterize_texels(mesh, o.resolution).fully_covered) / (double(o.resolution) * o.resolution);
    return rep;
  }
  if (!mesh.has_normals()) compute_smooth_normals(mesh);
  const size_t nt = mesh.triangle_count();
  // Face normals and areas.
  std::vector<glm::dvec3> fn(nt);
  std::vector<double> area(nt);
  for (size_t t = 0; t < nt; ++t) {
    const glm::dvec3 a(mesh.positions[mesh.indices[3 * t]]), b(mesh.positions[mesh.indices[3 * t + 1]]),
        c(mesh.positions[mesh.indices[3 * t + 2]]);
    const glm::dvec3 n = glm::cross(b - a, c - a);
    area[t] = 0.5 * glm::length(n);
    fn[t] = area[t] > 0 ? n / (2 * area[t]) : glm::dvec3(0, 0, 1);
  }
  // Face adjacency over edges of exactly welded positions.
  const std::vector<uint32_t> weld = weld_positions(mesh.positions);
  std::unordered_map<uint64_t, std::vector<uint32_t>> edge_faces;
  for (uint32_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = weld[mesh.indices[3 * t + size_t(k)]], b = weld[mesh.indices[3 * t + size_t((k + 1) % 3)]];
      edge_faces[(uint64_t(std::min(a, b)) << 32) | std::max(a, b)].push_back(t);
    }
  std::vector<std::vector<uint32_t>> adj(nt);
  for (const auto& [e, faces] : edge_faces)
    if (faces.size() == 2) {
      adj[faces[0]].push_back(faces[1]);
      adj[faces[1]].push_back(faces[0]);
    }
  // Grow charts from seeds in face order, within the angle of the seed's normal, over `faces`.
  std::vector<int32_t> chart_of(nt, -1);
  std::vector<uint8_t> allowed(nt, 0);
  auto grow = [&](const std::vector<uint32_t>& faces, double cos_max, std::vector<Chart>& out) {
    for (uint32_t f : faces) {
      allowed[f] = 1;
      chart_of[f] = -1;
    }
    for (uint32_t seed : faces) {
      if (chart_of[seed] >= 0) continue;
      Chart c;
      c.cos_max = cos_max;
      const int32_t id = int32_t(out.size()) + 1000000000;  // marks "taken in this growth"
      std::vector<uint32_t> stack{seed};
      chart_of[seed] = id;
      while (!stack.empty()) {
        const uint32_t f = stack.back();
        stack.pop_back();
        c.faces.push_back(f);
        c.axis += fn[f] * area[f];
        for (uint32_t g : adj[f])
          if (allowed[g] && chart_of[g] < 0 && glm::dot(fn[g], fn[seed]) >= cos_max) {
            chart_of[g] = id;
            stack.push_back(g);
          }
      }
      const double al = glm::length(c.axis);
      c.axis = al > 0 ? c.axis / al : fn[seed];
      out.push_back(std::move(c));
    }
    for (uint32_t f : faces) allowed[f] = 0;
  };
  std::vector<Chart> charts;
  {
    std::vector<uint32_t> all(nt);
    std::iota(all.begin(), all.end(), 0u);
    grow(all, std::cos(double(o.max_angle_deg) * 3.14159265358979 / 180.0), charts);
  }
  double s = 0, fold_scale = 0, pack_from = 0;
  const double res = o.resolution;
  for (int round = 0;; ++round) {
  // Flatten: project onto the plane of the chart's mean normal, then turn to the principal axes
  // so that the bounding box is tight.
  for (Chart& c : charts) {
    if (!c.corner.empty()) continue;  // flattened in an earlier round
    const glm::dvec3 n = c.axis;
    const glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 t = glm::normalize(glm::cross(helper, n)), b = glm::cross(n, t);
    c.corner.resize(c.faces.size() * 3);
    glm::dvec2 mean(0.0);
    for (size_t i = 0; i < c.faces.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3 p(mesh.positions[mesh.indices[3 * c.faces[i] + size_t(k)]]);
        c.corner[3 * i + size_t(k)] = {glm::dot(p, t), glm::dot(p, b)};
        mean += c.corner[3 * i + size_t(k)];
      }
    mean /= double(c.corner.size());
    double sxx = 0, syy = 0, sxy = 0;
    for (const glm::dvec2& q : c.corner) {
      const glm::dvec2 d = q - mean;
      sxx += d.x * d.x;
      syy += d.y * d.y;
      sxy += d.x * d.y;
    }
    const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
    const double ca = std::cos(angle), sa = std::sin(angle);
    c.lo = glm::dvec2(1e300);
    c.hi = glm::dvec2(-1e300);
    for (glm::dvec2& q : c.corner) {
      const glm::dvec2 d = q - mean;
      q = {ca * d.x + sa * d.y, -sa * d.x + ca * d.y};
      c.lo = glm::min(c.lo, q);
      c.hi = glm::max(c.hi, q);
    }
    if (c.hi.y - c.lo.y > c.hi.x - c.lo.x) {  // lie flat: shelves like wide boxes
      for (glm::dvec2& q : c.corner) q = {q.y, -q.x};
      c.lo = glm::dvec2(1e300);
      c.hi = glm::dvec2(-1e300);
      for (const glm::dvec2& q : c.corner) {
        c.lo = glm::min(c.lo, q);
        c.hi = glm::max(c.hi, q);
      }
    }
  }
  // Folds: a projected chart covering a texel centre twice. Tested at the first scale to try
  // (packing only shrinks it) and again at the packed one. The faces on both layers of a fold are
  // marked; regrow() peels them off such charts, and after ten rounds splits what still folds
  // into single triangles.
  std::vector<int32_t> owner;
  std::vector<uint8_t> fold_face(nt, 0);  // faces whose texel centres another face of their chart also covers
  auto find_folds = [&](double at, std::vector<uint8_t>& folded) {
    folded.assign(charts.size(), 0);
    std::fill(fold_face.begin(), fold_face.end(), 0);
    size_t n_folded = 0;
    for (size_t ci = 0; ci < charts.size(); ++ci) {
      const Chart& c = charts[ci];
      // The chart alone at the origin, on a grid of its own size.
      const int w = int(std::ceil((c.hi.x - c.lo.x) * at)) + 1, h = int(std::ceil((c.hi.y - c.lo.y) * at)) + 1;
      if (owner.size() < size_t(w) * size_t(h)) owner.resize(size_t(w) * size_t(h));
      std::fill(owner.begin(), owner.begin() + std::ptrdiff_t(size_t(w) * size_t(h)), -1);
      for (size_t i = 0; i < c.faces.size(); ++i) {
        glm::dvec2 v[3];
        for (int k = 0; k < 3; ++k) v[k] = (c.corner[3 * i + size_t(k)] - c.lo) * at;
        const int32_t f = int32_t(c.faces[i]);
        for_each_centre_in(v, w, h, [&](size_t id) {
          if (owner[id] >= 0) {
            if (!folded[ci]) ++n_folded;
            folded[ci] = 1;
            fold_face[size_t(f)] = fold_face[size_t(owner[id])] = 1;
          }
          owner[id] = f;
        });
      }
    }
    return n_folded;
  };
  auto regrow = [&](const std::vector<uint8_t>& folded) {
    std::vector<Chart> next;
    for (size_t ci = 0; ci < charts.size(); ++ci) {
      if (!folded[ci]) {
        next.push_back(std::move(charts[ci]));
        continue;
      }
      if (round < 10) {
        // The faces on either layer of a fold are peeled off and grown again with a narrower cone;
        // the rest of the chart is grown again as it was (the peeling may have cut it in parts).
        std::vector<uint32_t> keep, peel;
        for (uint32_t f : charts[ci].faces) (fold_face[f] ? peel : keep).push_back(f);
        const double angle = std::acos(std::clamp(charts[ci].cos_max, -1.0, 1.0));
        grow(keep, charts[ci].cos_max, next);
        grow(peel, std::cos(angle * 0.7), next);
      } else {
        for (uint32_t f : charts[ci].faces) grow({f}, 2.0, next);  // one chart per triangle cannot fold
      }
    }
    charts = std::move(next);
  };
  std::vector<uint8_t> folded;
  double scale = pack_from;
  if (pack_from == 0) {
    // The scale to try first: the area bound at 90 % fill, shrunk until the footprints with half
    // their gutter ring (neighbours share gutters) would fill 95 % (cheap: no placement yet).
    double total = 0;
    for (const Chart& c : charts) total += chart_area(c);
    scale = res * std::sqrt(0.90 / std::max(total, 1e-300));
    // Measured once at that scale: texels grow with the square of the scale, gutter rings with it.
    double cells = 0, ring = 0;
    for (const Chart& c : charts) {
      const Footprint f = make_footprint(c, scale, o.gutter);
      cells += f.cells;
      ring += 0.5 * double(f.reserved_cells - f.cells);
    }
    const double room = 0.95 * res * res;
    if (cells + ring > room && cells > 0) {  // solve cells x^2 + ring x = room for the factor x
      const double x = (-ring + std::sqrt(ring * ring + 4 * cells * room)) / (2 * cells);
      scale *= std::clamp(x, 0.05, 1.0);
    }
    if (round == 0) fold_scale = scale;  // the largest: splitting charts only lowers the scale
    if (find_folds(fold_scale, folded) > 0 && round < 15) {
      regrow(folded);
      continue;
    }
  }
  // Pack the charts' texel footprints into the square (raster first-fit), shrinking by 3 % until
  // they fit (or growing by 3 % while they do), then bisecting between the last scale that fit
  // and the first that did not (a 3 % step in scale is 6 % of the texels). A repack after folded
  // charts were split starts from the scale found and shrinks by 1 % steps.
  bool packed = false;
  double fails_at = 0;
  const double shrink = pack_from == 0 ? 0.97 : 0.99;
  for (int attempt = 0; attempt < 240 && !packed; ++attempt)
    if (!(packed = raster_pack(charts, scale, o.resolution, o.gutter))) {
      fails_at = scale;
      scale *= shrink;
    }
  if (packed && pack_from == 0) {
    for (int grow_step = 0; fails_at == 0 && grow_step < 10; ++grow_step) {
      if (!raster_pack(charts, scale * 1.03, o.resolution, o.gutter)) fails_at = scale * 1.03;
      else scale *= 1.03;
    }
    bool last_fit = true;  // raster_pack leaves the offsets of its last call
    for (int step = 0; fails_at > 0 && step < 4; ++step) {
      const double mid = std::sqrt(scale * fails_at);
      if ((last_fit = raster_pack(charts, mid, o.resolution, o.gutter))) scale = mid;
      else fails_at = mid;
    }
    if (!last_fit) raster_pack(charts, scale, o.resolution, o.gutter);
  }
  if (!packed)
    return Error::runtime("atlas: " + std::to_string(charts.size()) + " charts do not fit a " +
                          std::to_string(o.resolution) + " square with a gutter of " + std::to_string(o.gutter) +
                          " texels; raise the resolution");
  s = scale;
  // Folds that show at the packed scale (texel centres fall differently): split those charts and
  // pack again from the same scale, so that the others keep their sampling.
  if (find_folds(s, folded) == 0 || round == 15) break;
  regrow(folded);
  pack_from = s;
  }  // rounds
  // Write the UVs, splitting vertices where charts meet.
  Mesh out;
  out.submeshes = mesh.submeshes;
  out.indices.resize(mesh.indices.size());
  for (const Chart& c : charts) {
    std::unordered_map<uint32_t, uint32_t> local;
    for (size_t i = 0; i < c.faces.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = mesh.indices[3 * c.faces[i] + size_t(k)];
        auto [it, fresh] = local.try_emplace(v, uint32_t(out.positions.size()));
        if (fresh) {
          out.positions.push_back(mesh.positions[v]);
          out.normals.push_back(mesh.normals[v]);
          const glm::dvec2 q = chart_texel(c, c.corner[3 * i + size_t(k)], s) + c.offset;
          out.uvs.push_back(glm::vec2(float(q.x / res), float(1.0 - q.y / res)));
        }
        out.indices[3 * c.faces[i] + size_t(k)] = it->second;
      }
  }
  mesh = std::move(out);
  rep.charts = int(charts.size());
  // Stretch per triangle: 3D area over its flattened area (in world units, from the charts' own
  // double-precision corners, before the UVs are rounded to float), at least 1 for a projection.
  double sum = 0, wsum = 0;
  for (const Chart& c : charts)
    for (size_t i = 0; i < c.faces.size(); ++i) {
      const double a3 = area[c.faces[i]];
      if (a3 <= 0) continue;
      const glm::dvec2 e1 = c.corner[3 * i + 1] - c.corner[3 * i], e2 = c.corner[3 * i + 2] - c.corner[3 * i];
      const double flat = 0.5 * std::abs(e1.x * e2.y - e1.y * e2.x);
      const double st = flat > 0 ? a3 / flat : 1e9;
      rep.max_stretch = std::max(rep.max_stretch, st);
      sum += st * a3;
      wsum += a3;
    }
  rep.mean_stretch = wsum > 0 ? sum / wsum : 1;
  rep.texels_per_unit = s;
  rep.utilization = double(rasterize_texels(mesh, o.resolution).fully_covered) / (res * res);
  return rep;
}

}  // namespace lucent::bake
