#!/bin/bash
# The rough boundary's reflection of a lamp, in Lucent and in Cycles, against the microfacet
# model: a sphere (Blender's icosphere, 6 subdivisions, radius 1) whose inside absorbs everything,
# back-lit, 256 x 256; scripts/glint_bins.py prints the mean per view-angle bin of both images
# beside the model's. Needs Blender (Debian's package `blender`).
#   scripts/cycles-glint.sh BUILD [OUT] [SPP]
set -euo pipefail
build=$(readlink -f "$1")
out=${2:-$build/cycles-glint}
spp=${3:-64}
here=$(cd "$(dirname "$0")" && pwd)
command -v blender >/dev/null || { echo "cycles-glint: Blender is missing (apt-get install blender)"; exit 1; }
mkdir -p "$out"
cd "$out"
blender -b --factory-startup --python-expr "
import bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=6, radius=1.0)
bpy.ops.object.shade_smooth()
bpy.ops.wm.obj_export(filepath='sphere.obj', export_materials=False, export_uv=False, forward_axis='Y', up_axis='Z')
" >/dev/null
cat > glint.toml <<'TOML'
[stimulus]
name = "sphere-glint"
mesh = "sphere.obj"
[lighting]
preset = "back"
lamp_radius_deg = 1
[medium]
sigma_s = [0.0, 0.0, 0.0]
sigma_a = [100.0, 100.0, 100.0]
ior = 1.5
roughness = 0.2
size_mm = 20
[image]
width = 256
height = 256
TOML
"$build/bin/lucent" reference glint.toml --spp "$spp" --out lucent.exr --export-scene scene.json | tail -1
blender -b --factory-startup -P "$here/cycles_reference.py" -- scene.json cycles.exr --method volume --spp "$spp" \
  --threads 2 | grep 'cycles_reference.py'
blender -b --factory-startup -P "$here/glint_bins.py" -- scene.json lucent.exr cycles.exr | grep '|' | tee table.md
