#!/bin/bash
# Lucent's path tracer against Blender's Cycles on one scene (issue 16's speed goal, measured):
# the stimulus (a mesh, back-lit, marble at 100 mm by default) is exported by `lucent reference
# --export-scene` and rendered by both, each twice with different seeds; a renderer's relative
# noise is the relative RMSE between its two renders over sqrt(2) (`lucent compare`), the same
# measure for both, and its efficiency 1 / (noise^2 x seconds); the same for the noise of display
# values (sRGB at the first render's exposure, what a viewer sees, where dark parts count). Cycles renders the scene two ways
# (scripts/cycles_reference.py): random-walk subsurface scattering (what the issue timed), with its
# colour set to the medium's diffuse albedo (--albedo appearance) and with its colour set so that
# Cycles' walk has the medium's own sigma_t and single-scattering albedo (--albedo medium), and a
# volume inside a glass boundary (the same physics as Lucent's). Needs Blender (Debian's package
# `blender`; installed here when missing and run as root). Takes some minutes.
#
#   scripts/cycles-compare.sh BUILD MESH|STIMULUS.toml [OUT] [SIZE] [LUCENT_SPP] [CYCLES_SPP] [VOLUME_SPP]
#   scripts/cycles-compare.sh build/release ../shared/data/meshes/bunny/bunny_watertight.obj
# A mesh is rendered back-lit in marble at 100 mm; a stimulus file brings its own booth (a lamp)
# and [medium] (e.g. another size_mm).
set -euo pipefail
build=$(readlink -f "$1")
mesh=$(readlink -f "$2")
out=${3:-$build/cycles-compare}
size=${4:-512}
lspp=${5:-16}
cspp=${6:-256}
vspp=${7:-16}
lucent=$build/bin/lucent
here=$(cd "$(dirname "$0")" && pwd)
[ -x "$lucent" ] || { echo "cycles-compare: $lucent is not built"; exit 1; }
[ -f "$mesh" ] || { echo "cycles-compare: $2: no such mesh"; exit 1; }
if ! command -v blender >/dev/null; then
  if [ "$(id -u)" = 0 ]; then apt-get install -y -q --no-install-recommends blender >/dev/null
  else echo "cycles-compare: Blender is missing (apt-get install blender)"; exit 1; fi
fi
mkdir -p "$out"
cd "$out"
if [[ "$mesh" == *.toml ]]; then scene=(reference "$mesh" --width "$size" --height "$size")
else scene=(reference "$mesh" --lighting back --medium marble --width "$size" --height "$size"); fi
for s in 1 2; do
  "$lucent" "${scene[@]}" --spp "$lspp" --seed "$s" --out "lucent-$s.exr" --export-scene scene.json | tail -1
done
for s in 1 2; do
  blender -b --factory-startup -P "$here/cycles_reference.py" -- scene.json "cycles-rw-$s.exr" --method randomwalk \
    --spp "$cspp" --seed "$s" --threads 2 | grep 'cycles_reference.py'
  blender -b --factory-startup -P "$here/cycles_reference.py" -- scene.json "cycles-rwm-$s.exr" --method randomwalk \
    --albedo medium --spp "$cspp" --seed "$s" --threads 2 | grep 'cycles_reference.py'
  blender -b --factory-startup -P "$here/cycles_reference.py" -- scene.json "cycles-vol-$s.exr" --method volume \
    --spp "$vspp" --seed "$s" --threads 2 | grep 'cycles_reference.py'
done
for r in lucent cycles-rw cycles-rwm cycles-vol; do
  "$lucent" compare "$r-1.exr" "$r-2.exr" --json "$r-noise.json" --sheet "$r-seeds.png" >/dev/null
done
"$lucent" compare lucent-1.exr cycles-vol-1.exr --json lucent-vs-volume.json --sheet lucent-vs-volume.png >/dev/null
"$lucent" compare lucent-1.exr cycles-rw-1.exr --sheet lucent-vs-cycles-rw.png >/dev/null
"$lucent" compare lucent-1.exr cycles-rwm-1.exr --sheet lucent-vs-cycles-rwm.png >/dev/null
python3 - "$lspp" "$cspp" "$vspp" <<'EOF' | tee table.md
import json, math, sys
lspp, cspp, vspp = (int(a) for a in sys.argv[1:4])
def row(name, spp, prefix, side):
    j = json.load(open(prefix + "-noise.json"))
    noise = j["relative_rmse"] / math.sqrt(2)
    shown = j["display_rmse"] / math.sqrt(2)  # in display values, the dark parts counted as seen
    secs = [json.load(open(prefix + "-%d.json" % s))[side] for s in (1, 2)]
    t = sum(secs) / 2
    return name, spp, t, noise, 1.0 / (noise * noise * t), shown
rows = [row("Lucent (volumetric path tracer, guided)", lspp, "lucent", "seconds"),
        row("Cycles random-walk SSS, colour = the medium's diffuse albedo", cspp, "cycles-rw", "seconds"),
        row("Cycles random-walk SSS, the medium's sigma_t and alpha", cspp, "cycles-rwm", "seconds"),
        row("Cycles volume in a glass boundary", vspp, "cycles-vol", "seconds")]
print("| renderer | spp | seconds | relative noise | efficiency 1/(noise² s) | Lucent's time to this noise |"
      " display noise | Lucent's time to this display noise |")
print("|---|---|---|---|---|---|---|---|")
lt, ln, ls = rows[0][2], rows[0][3], rows[0][5]
for name, spp, t, n, e, d in rows:
    need = lt * (ln / n) ** 2  # noise falls as spp^-1/2: time grows as noise^-2
    need_d = lt * (ls / d) ** 2 if d > 0 else float("inf")
    print("| %s | %d | %.1f | %.4f | %.3g | %.1f s (%.2fx its time) | %.4f | %.1f s (%.2fx) |" %
          (name, spp, t, n, e, need, need / t, d, need_d, need_d / t))
v = json.load(open("lucent-vs-volume.json"))
print()
print("Lucent against Cycles' volume (same physics): scale %.3f, relative RMSE %.3f, silhouette IoU %.4f" %
      (v["scale"], v["relative_rmse"], v["silhouette_iou"]))
EOF
