#include "textures/selection.h"
#include "core/colour.h"
#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>

namespace lucent::textures {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The four bilinear taps of a UV (as sample_bilinear takes them) on an image of w x h.
struct Taps {
  uint32_t index[4];
  float weight[4];
};

Taps taps_of(const glm::vec2& uv, int w, int h) {
  const float fx = uv.x * float(w) - 0.5f, fy = (1.0f - uv.y) * float(h) - 0.5f;
  const float flx = std::floor(fx), fly = std::floor(fy);
  const int x0 = int(flx), y0 = int(fly);
  const float ax = fx - flx, ay = fy - fly;
  Taps t{};
  const int xs[4] = {x0, x0 + 1, x0, x0 + 1}, ys[4] = {y0, y0, y0 + 1, y0 + 1};
  const float ws[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
  for (int k = 0; k < 4; ++k) {
    const int x = std::clamp(xs[k], 0, w - 1), y = std::clamp(ys[k], 0, h - 1);
    t.index[k] = uint32_t(y) * uint32_t(w) + uint32_t(x);
    t.weight[k] = ws[k];
  }
  return t;
}

float albedo_of(float ao, float shading, const Candidate& c, AoEncoding e) {
  return srgb_decode(quantize_8bit(float(candidate_gray(c, double(ao), double(shading), e) / 255.0)));
}

Candidate grid_candidate(const Eq2Params& p) {
  Candidate c;
  c.params = p;
  return c;
}
}  // namespace

double candidate_gray(const Candidate& c, double ao, double shading, AoEncoding e) {
  const double i = ao_gray_level(c.family == 1 ? shading : ao, e);
  if (c.weight >= 1.0) return eq2(i, c.params);
  const double i2 = ao_gray_level(c.second_family == 1 ? shading : ao, e);
  return c.weight * eq2(i, c.params) + (1.0 - c.weight) * eq2(i2, c.second);
}

std::string candidate_label(const Candidate& c) {
  if (c.weight >= 1.0) return (c.family == 1 ? "sss_" : "") + candidate_name(c.params);
  char buf[48];
  std::snprintf(buf, sizeof buf, "combined_w%.2f", c.weight);
  return buf;
}

Image downscale(const Image& im, int factor) {
  if (factor <= 1 || im.empty()) return im;
  Image out(std::max(1, im.width / factor), std::max(1, im.height / factor), im.channels, 0.0f);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int c = 0; c < im.channels; ++c) {
        float s = 0;
        for (int j = 0; j < factor; ++j)
          for (int i = 0; i < factor; ++i)
            s += im.at(std::min(im.width - 1, x * factor + i), std::min(im.height - 1, y * factor + j), c);
        out.at(x, y, c) = s / float(factor * factor);
      }
  return out;
}

Status check_ao(const Image& ao, const std::string& source) {
  if (ao.empty()) return Error::bad_input(source + ": the AO texture is empty");
  if (ao.channels != 1) return Error::bad_input(source + ": the AO texture must have one gray channel");
  for (int y = 0; y < ao.height; ++y)
    for (int x = 0; x < ao.width; ++x)
      if (!std::isfinite(ao.at(x, y, 0))) {
        char buf[160];
        std::snprintf(buf, sizeof buf, ": texel (%d, %d) is %s; the AO texture must hold finite values", x, y,
                      std::isnan(ao.at(x, y, 0)) ? "NaN" : "infinite");
        return Error::bad_input(source + buf);
      }
  return {};
}

namespace {
Image albedo_image(const Image& ao, const Image* shading, const Candidate& c, AoEncoding e) {
  Image out(ao.width, ao.height, 1);
  for (size_t i = 0; i < ao.pixels.size(); ++i) out.pixels[i] = albedo_of(ao.pixels[i], shading ? shading->pixels[i] : 0.0f, c, e);
  return out;
}
}  // namespace

Image candidate_albedo(const Image& ao, const Eq2Params& p, AoEncoding e) { return albedo_image(ao, nullptr, grid_candidate(p), e); }

namespace {
// Texture 1's rule on any contrast: the lowest, ties to the larger pattern index, then grid order.
template <class Score>
size_t lowest_contrast(const std::vector<Candidate>& c, Score score) {
  size_t best = 0;
  for (size_t i = 1; i < c.size(); ++i) {
    const double d = score(c[i]) - score(c[best]);
    if (d < -1e-12 || (std::abs(d) <= 1e-12 && c[i].pattern_index > c[best].pattern_index)) best = i;
  }
  return best;
}
}  // namespace

size_t pick_texture1(const std::vector<Candidate>& c) {
  return lowest_contrast(c, [](const Candidate& k) { return k.score; });
}

size_t pick_texture1_by(const std::vector<Candidate>& c, ContrastMetric metric) {
  return lowest_contrast(c, [metric](const Candidate& k) {
    return metric == ContrastMetric::Michelson ? k.contrast.michelson_mean : k.contrast.rms_mean;
  });
}

size_t pick_texture2(const std::vector<Candidate>& c) {
  size_t best = 0;
  for (size_t i = 1; i < c.size(); ++i) {
    const double d = c[i].pattern_index - c[best].pattern_index;
    if (d > 1e-12 || (std::abs(d) <= 1e-12 && c[i].score < c[best].score - 1e-12)) best = i;
  }
  return best;
}

Result<SelectionResult> select_textures(const raytrace::RayScene& scene, const Mesh& mesh, const Image& ao,
                                        const std::string& ao_source, const EnvironmentSampler& env,
                                        const SelectionOptions& o) {
  if (o.grid.empty()) return Error::bad_input("texture selection: the parameter grid is empty");
  for (const Eq2Params& p : o.grid)
    if (Status s = check_eq2(p); !s) return s.error();
  if (Status s = check_ao(ao, ao_source); !s) return s.error();
  if (!(o.exposure >= 0.0f) || !std::isfinite(o.exposure)) return Error::bad_input("the selection renders' exposure must be a positive number");
  Result<SubbandAnalyzer> probe = SubbandAnalyzer::make(o.render.width, o.render.height, o.bank);
  if (!probe) return probe.error();

  SelectionResult r;
  auto t0 = std::chrono::steady_clock::now();
  RenderOptions ro = o.render;
  if (o.progress) ro.progress = [&](double f) { o.progress(o.render.bounces > 0 ? "primary" : "irradiance", f); };
  // With bounces the frame only needs the primary hits: one irradiance iteration is enough.
  if (o.render.bounces > 0) ro.spp = 1;
  Result<SelectionFrame> frame = trace_frame(scene, mesh, env, ro);
  if (!frame) return frame.error();
  r.rays = frame->rays;
  for (uint8_t m : frame->mask) r.object_pixels += m;
  if (r.object_pixels == 0) return Error::bad_input(ao_source + ": the object covers no pixel of the selection render");

  std::vector<glm::vec3> white;
  RenderOptions full = o.render;
  full.progress = nullptr;
  if (o.render.bounces > 0) {
    Result<std::vector<glm::vec3>> w = shade_path_traced(scene, mesh, env, *frame, nullptr, full);
    if (!w) return w.error();
    white = std::move(w).value();
  } else {
    white = shade_direct(*frame, nullptr);
  }
  r.exposure = o.exposure > 0.0f ? o.exposure : auto_exposure(*frame, white);
  r.untextured_metric = to_metric_image(*frame, white, r.exposure, o.view);
  r.untextured_render = to_display_image(*frame, white, r.exposure, o.view);
  const std::vector<uint8_t> metric_mask = blurred_mask(r.untextured_metric, o.mask);
  for (uint8_t m : metric_mask) r.metric_pixels += m;
  if (r.metric_pixels == 0)
    return Error::bad_input(ao_source + ": after the mask blur no object pixel is left to measure (the object covers " +
                            std::to_string(r.object_pixels) + " pixels); render larger or blur less");
  if (Result<ContrastScore> c = probe->score(r.untextured_metric, metric_mask); c) r.untextured_contrast = *c;
  else return c.error();
  r.seconds_frame = since(t0);

  // Candidates: one bilinear lookup of Eq. 2 per pixel under direct lighting, a full render otherwise.
  t0 = std::chrono::steady_clock::now();
  std::vector<Taps> taps(frame->mask.size());
  std::vector<uint32_t> pixels;
  for (size_t p = 0; p < frame->mask.size(); ++p)
    if (frame->mask[p]) {
      taps[p] = taps_of(frame->uv[p], ao.width, ao.height);
      pixels.push_back(uint32_t(p));
    }
  const Image* shading = o.shading.get();
  if (shading && (shading->width != ao.width || shading->height != ao.height || shading->channels != 1))
    return Error::bad_input(ao_source + ": the shading map must be one gray channel of the AO texture's size");
  if (shading)
    if (Status s = check_ao(*shading, ao_source + " (shading map)"); !s) return s.error();
  const size_t families = shading ? 2 : 1, total = o.grid.size() * families;
  r.candidates.resize(total);
  std::atomic<size_t> next{0}, done{0};
  std::mutex m;
  Status failure;
  const int threads = o.render.bounces > 0 ? 1  // the path tracer is parallel inside
                                           : thread_count(o.render.threads);
  // Renders candidate c (its params already set) and scores it.
  auto score = [&](Candidate& c, SubbandAnalyzer& an) -> Status {
    std::vector<glm::vec3> lin;
    if (o.render.bounces > 0) {
      const Image albedo = albedo_image(ao, shading, c, o.ao_encoding);
      Result<std::vector<glm::vec3>> img = shade_path_traced(scene, mesh, env, *frame, &albedo, full);
      if (!img) return img.error();
      lin = std::move(img).value();
    } else {
      lin.assign(frame->white.size(), glm::vec3(0));
      for (uint32_t px : pixels) {
        const Taps& t = taps[px];
        float a = 0;
        for (int k = 0; k < 4; ++k)
          a += t.weight[k] * albedo_of(ao.pixels[t.index[k]], shading ? shading->pixels[t.index[k]] : 0.0f, c, o.ao_encoding);
        lin[px] = frame->white[px] * a;
      }
    }
    c.metric = to_metric_image(*frame, lin, r.exposure, o.view);
    Result<ContrastScore> cs = an.score(c.metric, metric_mask);
    if (!cs) return cs.error();
    Result<double> pi = shading_pattern_index(r.untextured_metric, c.metric);
    if (!pi) return pi.error();
    c.contrast = *cs;
    c.pattern_index = *pi;
    c.score = o.contrast == ContrastMetric::Michelson ? c.contrast.michelson_mean : c.contrast.rms_mean;
    if (o.keep_renders) c.render = to_display_image(*frame, lin, r.exposure, o.view);
    else c.metric = MetricImage{};
    return {};
  };
  auto work = [&]() {
    Result<SubbandAnalyzer> an = SubbandAnalyzer::make(o.render.width, o.render.height, o.bank);
    if (!an) return;
    for (size_t i; (i = next.fetch_add(1)) < total;) {
      if (o.cancel && o.cancel->load()) {
        std::lock_guard<std::mutex> lock(m);
        failure = Error::runtime("cancelled");
        return;
      }
      Candidate& c = r.candidates[i];
      c.params = o.grid[i % o.grid.size()];
      c.family = int(i / o.grid.size());
      if (Status st = score(c, *an); !st) {
        std::lock_guard<std::mutex> lock(m);
        failure = st;
        return;
      }
      const size_t d = done.fetch_add(1) + 1;
      if (o.progress) {
        std::lock_guard<std::mutex> lock(m);
        o.progress("candidates", double(d) / double(total));
      }
    }
  };
  run_workers(threads, work);
  if (!failure) return failure.error();
  r.seconds_candidates = since(t0);
  r.texture1 = pick_texture1(r.candidates);
  r.texture2 = pick_texture2(r.candidates);
  r.texture1_michelson = pick_texture1_by(r.candidates, ContrastMetric::Michelson);
  r.texture1_rms = pick_texture1_by(r.candidates, ContrastMetric::Rms);
  if (o.combine_weight >= 0.0) {
    if (!(o.combine_weight <= 1.0)) return Error::bad_input("the combined texture's weight must be 0 to 1");
    Result<SubbandAnalyzer> an = SubbandAnalyzer::make(o.render.width, o.render.height, o.bank);
    if (!an) return an.error();
    const size_t a = o.combine_first >= 0 ? size_t(o.combine_first) : r.texture1,
                 b = o.combine_second >= 0 ? size_t(o.combine_second) : r.texture2;
    if (a >= r.candidates.size() || b >= r.candidates.size()) return Error::runtime("texture selection: no such candidate to combine");
    r.combined.params = r.candidates[a].params;
    r.combined.family = r.candidates[a].family;
    r.combined.second = r.candidates[b].params;
    r.combined.second_family = r.candidates[b].family;
    r.combined.weight = std::min(o.combine_weight, 1.0 - 1e-12);  // weight 1 would be texture 1 itself
    if (Status st = score(r.combined, *an); !st) return st.error();
    r.has_combined = true;
  }
  return r;
}

int robust_sheet_factor(int width) { return std::max(1, width / 128); }

std::string condition_label(const RobustResult& r, size_t i) {
  return "view " + std::to_string(r.view[i]) + "/" + std::to_string(r.views) + ", " + r.lighting[i];
}

Result<RobustResult> select_robust(const raytrace::RayScene& scene, const Mesh& mesh, const Image& ao,
                                   const std::string& ao_source, const EnvironmentSampler& env,
                                   const SelectionOptions& o, int views, const std::vector<std::string>& lightings,
                                   RobustRule rule) {
  if (views < 1 || views > 64) return Error::bad_input("texture selection: the number of views must be 1 to 64");
  if (lightings.empty()) return Error::bad_input("texture selection: no lighting given");
  for (const std::string& l : lightings)
    if (!selection_lighting_known(l))
      return Error::bad_input("texture selection: unknown lighting '" + l + "' (diffused, top, front or back)");
  RobustResult rr;
  rr.views = views;
  rr.rule = rule;
  const size_t conditions = size_t(views) * lightings.size();
  for (int v = 0; v < views; ++v)
    for (const std::string& l : lightings) {
      SelectionOptions co = o;
      co.render.view_direction = turned_view(o.render.view_direction, v, views);
      co.render.lighting = l;
      const size_t index = rr.results.size();
      if (o.progress)
        co.progress = [&, index](const char* phase, double f) {
          (void)phase;
          o.progress("conditions", (double(index) + f) / double(conditions));
        };
      Result<SelectionResult> r = select_textures(scene, mesh, ao, ao_source, env, co);
      if (!r) return Error{r.error().kind, "view " + std::to_string(v) + ", " + l + ": " + r.error().message, r.error().setting};
      if (index > 0 && o.keep_renders)  // the robust sheet shows these small
        for (Candidate& c : r->candidates) {
          c.render = downscale(c.render, robust_sheet_factor(o.render.width));
          c.metric = MetricImage{};
        }
      rr.view.push_back(v);
      rr.lighting.push_back(l);
      rr.results.push_back(std::move(r).value());
    }
  const size_t n = rr.results[0].candidates.size();
  rr.mean_contrast.assign(n, 0);
  rr.worst_contrast.assign(n, -1e300);
  rr.mean_pattern.assign(n, 0);
  rr.worst_pattern.assign(n, 1e300);
  for (const SelectionResult& r : rr.results)
    for (size_t i = 0; i < n; ++i) {
      const Candidate& c = r.candidates[i];
      rr.mean_contrast[i] += c.score / double(conditions);
      rr.worst_contrast[i] = std::max(rr.worst_contrast[i], c.score);
      rr.mean_pattern[i] += c.pattern_index / double(conditions);
      rr.worst_pattern[i] = std::min(rr.worst_pattern[i], c.pattern_index);
    }
  // The same tie rules as one condition's, on the aggregated scores.
  auto pick = [&](const std::vector<double>& contrast, const std::vector<double>& pattern, bool first) {
    std::vector<Candidate> agg(n);
    for (size_t i = 0; i < n; ++i) {
      agg[i].score = contrast[i];
      agg[i].pattern_index = pattern[i];
    }
    return first ? pick_texture1(agg) : pick_texture2(agg);
  };
  rr.texture1_mean = pick(rr.mean_contrast, rr.mean_pattern, true);
  rr.texture1_worst = pick(rr.worst_contrast, rr.worst_pattern, true);
  rr.texture2_mean = pick(rr.mean_contrast, rr.mean_pattern, false);
  rr.texture2_worst = pick(rr.worst_contrast, rr.worst_pattern, false);
  rr.chosen = rr.results[0];
  rr.chosen.texture1 = rule == RobustRule::Mean ? rr.texture1_mean : rr.texture1_worst;
  rr.chosen.texture2 = rule == RobustRule::Mean ? rr.texture2_mean : rr.texture2_worst;
  if (rr.chosen.has_combined && (rr.chosen.texture1 != rr.results[0].texture1 || rr.chosen.texture2 != rr.results[0].texture2)) {
    // The combined texture of the robust pair, under condition 0 (a grid of the two alone).
    SelectionOptions co = o;
    co.render.lighting = lightings[0];
    co.combine_first = int(rr.chosen.texture1);
    co.combine_second = int(rr.chosen.texture2);
    co.keep_renders = o.keep_renders;
    co.progress = nullptr;
    Result<SelectionResult> pair = select_textures(scene, mesh, ao, ao_source, env, co);
    if (!pair) return pair.error();
    rr.chosen.combined = pair->combined;
  }
  return rr;
}

}  // namespace lucent::textures
