#include "render/environment.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "io/image_io.h"

namespace lucent {

namespace {
constexpr float kPi = 3.14159265358979f;

// Real SH basis, bands 0-2.
std::array<float, 9> sh_basis(const glm::vec3& d) {
  const float x = d.x, y = d.y, z = d.z;
  return {0.282095f,         0.488603f * y,        0.488603f * z,
          0.488603f * x,     1.092548f * x * y,    1.092548f * y * z,
          0.315392f * (3.0f * z * z - 1.0f), 1.092548f * x * z, 0.546274f * (x * x - y * y)};
}

// The clamped cosine's SH coefficients per band (Ramamoorthi & Hanrahan 2001): radiance SH times
// these gives irradiance SH.
constexpr double kCosineBand[9] = {kPi, 2 * kPi / 3, 2 * kPi / 3, 2 * kPi / 3, kPi / 4, kPi / 4, kPi / 4, kPi / 4, kPi / 4};

float luminance(const glm::vec3& c) { return 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b; }

struct Equirect {
  int w = 0, h = 0;
  std::vector<glm::vec3> px;
  const glm::vec3& at(int x, int y) const { return px[size_t(y) * size_t(w) + size_t(x)]; }
};

Equirect box_downsample(const Equirect& src, int w, int h) {
  Equirect out{w, h, std::vector<glm::vec3>(size_t(w) * size_t(h), glm::vec3(0.0f))};
  const int fx = std::max(1, src.w / w), fy = std::max(1, src.h / h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      glm::vec3 s(0.0f);
      int n = 0;
      for (int j = 0; j < fy; ++j)
        for (int i = 0; i < fx; ++i) {
          const int sx = std::min(x * fx + i, src.w - 1), sy = std::min(y * fy + j, src.h - 1);
          s += src.at(sx, sy);
          ++n;
        }
      out.px[size_t(y) * size_t(w) + size_t(x)] = s / float(n);
    }
  return out;
}

glm::vec3 bilinear(const std::vector<glm::vec3>& img, int w, int h, float u, float v) {
  const float x = u * float(w) - 0.5f, y = v * float(h) - 0.5f;
  const float x0f = std::floor(x), y0f = std::floor(y);
  const float fx = x - x0f, fy = y - y0f;
  auto wrap = [w](int i) { return ((i % w) + w) % w; };
  auto clampy = [h](int j) { return std::clamp(j, 0, h - 1); };
  const int x0 = wrap(int(x0f)), x1 = wrap(int(x0f) + 1), y0 = clampy(int(y0f)), y1 = clampy(int(y0f) + 1);
  auto at = [&](int i, int j) { return img[size_t(j) * size_t(w) + size_t(i)]; };
  return (at(x0, y0) * (1 - fx) + at(x1, y0) * fx) * (1 - fy) + (at(x0, y1) * (1 - fx) + at(x1, y1) * fx) * fy;
}
}  // namespace

glm::vec3 equirect_direction(float u, float v) {
  const float phi = (u - 0.5f) * 2.0f * kPi, theta = v * kPi;
  return {std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)};
}

void equirect_uv(const glm::vec3& d, float& u, float& v) {
  u = 0.5f + std::atan2(d.x, -d.z) / (2.0f * kPi);
  v = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / kPi;
}

Result<Environment> make_environment(const Image& img, const std::string& source) {
  if (img.width < 8 || img.height < 4 || img.channels < 3)
    return Error::bad_input(source + ": an environment map must be an RGB image of at least 8 x 4 pixels");
  if (img.width != 2 * img.height)
    return Error::bad_input(source + ": an equirectangular environment is twice as wide as high; this one is " +
                            std::to_string(img.width) + " x " + std::to_string(img.height));
  Equirect src{img.width, img.height, std::vector<glm::vec3>(size_t(img.width) * size_t(img.height))};
  double lum = 0.0, area = 0.0;
  for (int y = 0; y < img.height; ++y) {
    const float sin_t = std::sin((float(y) + 0.5f) / float(img.height) * kPi);
    for (int x = 0; x < img.width; ++x) {
      glm::vec3 c(img.at(x, y, 0), img.at(x, y, 1), img.at(x, y, 2));
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(c[k]) || c[k] < 0.0f) c[k] = 0.0f;  // a bad texel must not poison the map
      src.px[size_t(y) * size_t(img.width) + size_t(x)] = c;
      lum += double(luminance(c)) * sin_t;
      area += sin_t;
    }
  }
  const double mean = lum / area;
  if (!(mean > 0.0)) return Error::bad_input(source + ": the environment map is black");

  Environment env;
  env.source = source;
  env.scale = float(1.0 / mean);
  for (glm::vec3& c : src.px) c *= env.scale;

  // Irradiance SH: project radiance, then fold in the clamped-cosine lobe per band.
  std::array<glm::dvec3, 9> L{};
  const double dphi = 2.0 * kPi / src.w, dtheta = kPi / src.h;
  for (int y = 0; y < src.h; ++y) {
    const float v = (float(y) + 0.5f) / float(src.h);
    const double domega = dphi * dtheta * std::sin(v * kPi);
    for (int x = 0; x < src.w; ++x) {
      const glm::vec3 d = equirect_direction((float(x) + 0.5f) / float(src.w), v);
      const auto Y = sh_basis(d);
      const glm::dvec3 c(src.at(x, y));
      for (int k = 0; k < 9; ++k) L[size_t(k)] += c * double(Y[size_t(k)]) * domega;
    }
  }
  for (int k = 0; k < 9; ++k) env.irradiance_sh[size_t(k)] = glm::vec3(L[size_t(k)] * kCosineBand[k]);

  const Equirect small = box_downsample(src, 64, 32);
  env.radiance_width = small.w;
  env.radiance_height = small.h;
  env.radiance = small.px;

  // Specular prefilter: from a 128 x 64 copy into 64 x 32 levels.
  const Equirect lo = box_downsample(src, 128, 64);
  std::vector<glm::vec3> dirs(lo.px.size());
  std::vector<float> solid(lo.px.size());
  for (int y = 0; y < lo.h; ++y)
    for (int x = 0; x < lo.w; ++x) {
      const float v = (float(y) + 0.5f) / float(lo.h);
      dirs[size_t(y * lo.w + x)] = equirect_direction((float(x) + 0.5f) / float(lo.w), v);
      solid[size_t(y * lo.w + x)] = std::sin(v * kPi);
    }
  env.width = 64;
  env.height = 32;
  env.level_alpha = {0.02f, 0.05f, 0.12f, 0.3f, 0.7f};
  for (float a : env.level_alpha) {
    std::vector<glm::vec3> level(size_t(env.width) * size_t(env.height));
    for (int y = 0; y < env.height; ++y)
      for (int x = 0; x < env.width; ++x) {
        const glm::vec3 r = equirect_direction((float(x) + 0.5f) / float(env.width), (float(y) + 0.5f) / float(env.height));
        glm::vec3 sum(0.0f);
        float wsum = 0.0f, best = -2.0f;
        glm::vec3 nearest(0.0f);
        for (size_t i = 0; i < dirs.size(); ++i) {
          const float c = glm::dot(r, dirs[i]);
          if (c > best) {
            best = c;
            nearest = lo.px[i];
          }
          if (c <= 0.0f) continue;
          const float tan2_half = (1.0f - c) / (1.0f + c);  // tan^2 of half the angle: delta of the half vector
          const float e = tan2_half / (a * a);
          if (e > 40.0f) continue;
          const float w = std::exp(-e) * solid[i];
          sum += w * lo.px[i];
          wsum += w;
        }
        level[size_t(y * env.width + x)] = wsum > 1e-20f ? sum / wsum : nearest;
      }
    env.levels.push_back(std::move(level));
  }
  return env;
}

Result<Environment> load_environment(const std::filesystem::path& path) {
  Result<Image> img = read_image(path);
  if (!img) return img.error();
  return make_environment(*img, path.string());
}

Image procedural_environment_image() {
  const int w = 256, h = 128;
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::vec3 d = equirect_direction((float(x) + 0.5f) / w, (float(y) + 0.5f) / h);
      glm::vec3 c;
      if (d.y >= 0.0f) c = glm::mix(glm::vec3(0.9f, 0.95f, 1.0f), glm::vec3(1.3f, 1.35f, 1.5f), d.y);  // sky
      else c = glm::vec3(0.35f, 0.3f, 0.25f);                                                         // floor
      // A window up and to the front-left: a bright patch that gives highlights a place to be.
      const float az = std::atan2(d.x, -d.z), el = std::asin(std::clamp(d.y, -1.0f, 1.0f));
      if (az > -1.2f && az < -0.5f && el > 0.25f && el < 0.8f) c = glm::vec3(9.0f, 8.5f, 7.5f);
      for (int k = 0; k < 3; ++k) img.at(x, y, k) = c[k];
    }
  return img;
}

Environment make_procedural_environment() {
  Result<Environment> env = make_environment(procedural_environment_image(), "procedural");
  return std::move(env).value();  // a fixed, valid image: cannot fail
}

glm::vec3 sh_irradiance(const std::array<glm::vec3, 9>& sh, const glm::vec3& n) {
  const auto Y = sh_basis(n);
  glm::vec3 e(0.0f);
  for (int k = 0; k < 9; ++k) e += sh[size_t(k)] * Y[size_t(k)];
  return glm::max(e, glm::vec3(0.0f));
}

glm::vec3 environment_irradiance(const Environment& env, const glm::vec3& n) { return sh_irradiance(env.irradiance_sh, n); }

FoldedEnvironment fold_to_observer_side(const Environment& env, const glm::vec3& w) {
  std::array<glm::dvec3, 9> L{};
  glm::dvec3 total(0.0);
  const int W = env.radiance_width, H = env.radiance_height;
  const double dphi = 2.0 * kPi / W, dtheta = kPi / H;
  for (int y = 0; y < H; ++y) {
    const float v = (float(y) + 0.5f) / float(H);
    const double domega = dphi * dtheta * std::sin(v * kPi);
    for (int x = 0; x < W; ++x) {
      const glm::vec3 d = equirect_direction((float(x) + 0.5f) / float(W), v);
      const float dw = glm::dot(d, w);
      // A texel behind the plane lands at its mirror image in front; one in front stays.
      const glm::vec3 to = dw >= 0.0f ? d : d - 2.0f * dw * w;
      const auto Y = sh_basis(to);
      const glm::dvec3 c(env.radiance[size_t(y) * size_t(W) + size_t(x)]);
      for (int k = 0; k < 9; ++k) L[size_t(k)] += c * double(Y[size_t(k)]) * domega;
      total += c * domega;
    }
  }
  FoldedEnvironment f;
  for (int k = 0; k < 9; ++k) f.irradiance_sh[size_t(k)] = glm::vec3(L[size_t(k)] * kCosineBand[k]);
  f.lights = glm::vec3(total / double(kPi));
  return f;
}

glm::vec3 environment_prefiltered(const Environment& env, const glm::vec3& d, float alpha) {
  float u, v;
  equirect_uv(d, u, v);
  const auto& la = env.level_alpha;
  const float a = std::clamp(alpha, la.front(), la.back());
  size_t i = 0;
  while (i + 2 < la.size() && a > la[i + 1]) ++i;
  const float t = std::clamp((std::log(a) - std::log(la[i])) / (std::log(la[i + 1]) - std::log(la[i])), 0.0f, 1.0f);
  const glm::vec3 c0 = bilinear(env.levels[i], env.width, env.height, u, v);
  const glm::vec3 c1 = bilinear(env.levels[i + 1], env.width, env.height, u, v);
  return glm::mix(c0, c1, t);
}

}  // namespace lucent
