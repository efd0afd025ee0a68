#include "render/effect_choice.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "render/gl.h"
#include "render/gl_util.h"

namespace lucent {

double relative_difference(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height || a.channels != 4 || b.channels != 4) return INFINITY;
  double se = 0, sum = 0;
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (!(a.at(x, y, 3) > 0.0f)) continue;
      for (int c = 0; c < 3; ++c) {
        const double d = double(a.at(x, y, c)) - double(b.at(x, y, c));
        se += d * d;
        sum += double(a.at(x, y, c));
        ++n;
      }
    }
  if (n == 0) return 0.0;
  const double mean = sum / double(n);
  return mean > 0.0 ? std::sqrt(se / double(n)) / mean : std::sqrt(se / double(n));
}

namespace {

double median_frame_ms(StimulusRenderer& renderer, StimulusScene scene, Effects fx, RenderSize size, int frames) {
  scene.effects_override = fx;
  Framebuffer fb(size.width, size.height, Framebuffer::Format::RGBA32F);
  std::vector<double> ms;
  for (int f = -1; f < frames; ++f) {
    fb.bind();
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const auto t0 = std::chrono::steady_clock::now();
    if (!renderer.draw(scene, size)) return 0.0;
    glFinish();
    if (f >= 0) ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms.empty() ? 0.0 : ms[ms.size() / 2];
}

}  // namespace

Result<EffectChoice> choose_effects(StimulusRenderer& renderer, const LoadedStimulus& stim, double tolerance,
                                    RenderSize probe, int timed_frames) {
  LoadedStimulus small = stim;
  small.spec.width = probe.width;
  small.spec.height = probe.height;
  StimulusScene sc = small.scene();
  EffectChoice ch;
  ch.full = ch.chosen = effects_for(sc.material, sc.lighting, sc.texture != nullptr);
  sc.effects_override = ch.full;
  Result<RenderOutput> full = renderer.render(sc, probe);
  if (!full) return full.error();
  const struct {
    Effects::Bit bit;
    const char* name;
  } optional[] = {{Effects::Specular, "specular"}, {Effects::Texture, "texture"}, {Effects::Ambient, "ambient"},
                  {Effects::Shadows, "shadows"}, {Effects::Occlusion, "occlusion"}};
  for (const auto& o : optional) {
    if (!ch.full.has(o.bit)) continue;
    // The translucent mode's back form needs the light's depth map: shadows are part of it.
    if (o.bit == Effects::Shadows && ch.full.has(Effects::Translucent)) continue;
    sc.effects_override = ch.full.with(o.bit, false);
    Result<RenderOutput> r = renderer.render(sc, probe);
    if (!r) return r.error();
    ch.items.push_back({o.name, relative_difference(full->color, r->color), true});
  }
  std::vector<size_t> order(ch.items.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return ch.items[a].difference < ch.items[b].difference; });
  for (size_t i : order) {
    if (ch.items[i].difference >= tolerance) break;
    Effects trial = ch.chosen;
    for (const auto& o : optional)
      if (ch.items[i].name == o.name) trial = trial.with(o.bit, false);
    sc.effects_override = trial;
    Result<RenderOutput> r = renderer.render(sc, probe);
    if (!r) return r.error();
    const double d = relative_difference(full->color, r->color);
    if (d < tolerance) {
      ch.chosen = trial;
      ch.difference = d;
      ch.items[i].kept = false;
    }
  }
  StimulusScene at_size = stim.scene();
  const RenderSize size{stim.spec.width, stim.spec.height};
  ch.ms_full = median_frame_ms(renderer, at_size, ch.full, size, timed_frames);
  ch.ms_chosen = median_frame_ms(renderer, at_size, ch.chosen, size, timed_frames);
  return ch;
}

}  // namespace lucent
