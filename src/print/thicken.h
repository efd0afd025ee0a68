// Walls thinner than the printer builds, made thicker: where the pre-flight's inward ray from a
// triangle meets the solid's other side closer than the minimum wall, both sides move apart
// along their outward normals by what is missing (plus 5 %), a few rounds until none is left.
// The shape changes there by at most half the minimum wall on each side; the UVs stay.
#pragma once

#include "core/mesh.h"
#include "core/result.h"

namespace lucent::print {

struct ThickenReport {
  size_t thin_before = 0, thin_after = 0;  // triangles with a thinner wall behind them
  size_t vertices_moved = 0;
  int rounds = 0;
  double thinnest_before_mm = 0, thinnest_after_mm = 0;
};

// `mm_per_unit`: the print's scale (the export's size_mm over the mesh's longest side).
Result<ThickenReport> thicken_thin_walls(Mesh& mesh, double mm_per_unit, double min_wall_mm, int max_rounds = 4);

}  // namespace lucent::print
