// Texel rasterisation in UV space: for each covered texel the surface point and the interpolated
// normal. A texel a triangle covers only partly still gets a point on that triangle (the closest
// to the texel's centre), so seams do not darken. And dilation of baked values into the gutters.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "core/image.h"
#include "core/mesh.h"

namespace lucent::bake {

struct TexelSet {
  int resolution = 0;
  std::vector<uint32_t> texel;  // y * resolution + x; rows from the image's top
  std::vector<glm::vec3> position, normal;
  size_t fully_covered = 0;     // texels whose centre lies inside a triangle
};

// Needs UVs and normals. Texels whose centre lies in a triangle come first for that texel; the
// partly covered ones are added from the triangles' edges.
TexelSet rasterize_texels(const Mesh& mesh, int resolution);

// Fills up to `passes` rings of texels around the covered ones with the mean of their covered
// neighbours (8-neighbourhood). `covered` marks the texels that hold values.
void dilate(Image& image, std::vector<uint8_t>& covered, int passes);

}  // namespace lucent::bake
