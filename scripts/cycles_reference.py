# Renders a scene that `lucent reference --export-scene SCENE.json` wrote, in Blender's Cycles
# (CPU), so that Lucent's path tracer can be measured against an independent renderer on the
# same mesh, camera, lamp and medium. Run by scripts/cycles-compare.sh; by hand:
#
#   blender -b --factory-startup -P scripts/cycles_reference.py -- SCENE.json OUT.exr \
#       --method volume|randomwalk [--albedo appearance|medium] --spp N --seed S --threads T
#
# volume: the same physics as Lucent's tracer: a Glass BSDF boundary (GGX, roughness sqrt(alpha),
#   the medium's ior) around Volume Scatter (sigma_s per mesh unit, Henyey-Greenstein g) plus
#   Volume Absorption (sigma_a), homogeneous, with every bounce limit at Cycles' maximum.
# randomwalk: Cycles' random-walk subsurface scattering (Principled BSDF), the setting issue 16's
#   speed goal names, with the medium's ior and g and the boundary's roughness, and its colour and
#   radius chosen one of two ways (--albedo):
#   appearance: colour = the medium's diffuse albedo (Jensen et al. 2001's R_d for its
#     single-scattering albedo and ior), radius = 1 / sigma_t per channel. The object has the
#     medium's colour, but Cycles turns that colour into a single-scattering albedo for its own
#     boundary (no internal reflection), so the medium it walks through absorbs several times as
#     much per event as the one asked for (marble: 1 - alpha 0.007 against 0.001).
#   medium: the colour whose single-scattering albedo, by Cycles' own remapping (Blender 3.x,
#     subsurface_random_walk_remap, inverted here by bisection), is the medium's, and radius =
#     1 / sigma_t' (reduced extinction sigma_s (1 - g) + sigma_a), so that Cycles' walk has the
#     medium's sigma_t and alpha; only its boundary model and its bounce limit differ.
#
# Writes OUT.exr (linear RGBA, alpha = coverage, the film transparent so the background is 0) and
# OUT.json with the render's seconds as Cycles reports them (scene build excluded) and its settings.
import json
import math
import os
import sys
import time

import bpy
from mathutils import Matrix, Vector


def fail(msg):
    print("cycles_reference.py: " + msg, file=sys.stderr)
    sys.exit(2)


def parse(argv):
    if "--" not in argv:
        fail("usage: blender -b -P cycles_reference.py -- SCENE.json OUT.exr [--method M] [--albedo A] [--spp N] [--seed S] [--threads T]")
    a = argv[argv.index("--") + 1:]
    if len(a) < 2:
        fail("SCENE.json and OUT.exr are required")
    opts = {"scene": a[0], "out": a[1], "method": "volume", "spp": 64, "seed": 1, "threads": 0,
            "albedo": "appearance"}
    i = 2
    while i < len(a):
        key = a[i].lstrip("-")
        if key not in opts or i + 1 >= len(a):
            fail("unknown or incomplete option " + a[i])
        opts[key] = a[i + 1] if key in ("method", "albedo") else int(a[i + 1])
        i += 2
    if opts["method"] not in ("volume", "randomwalk"):
        fail("--method must be volume or randomwalk, not " + opts["method"])
    if opts["albedo"] not in ("appearance", "medium"):
        fail("--albedo must be appearance or medium, not " + opts["albedo"])
    if opts["spp"] < 1:
        fail("--spp must be at least 1")
    return opts


def diffuse_albedo(single, ior):
    # Jensen et al. 2001, Eq. 2's total diffuse reflectance of a semi-infinite medium.
    fdr = -1.440 / ior ** 2 + 0.710 / ior + 0.668 + 0.0636 * ior
    A = (1.0 + fdr) / (1.0 - fdr)
    s = math.sqrt(3.0 * (1.0 - single))
    return 0.5 * single * (1.0 + math.exp(-4.0 / 3.0 * A * s)) * math.exp(-s)


def cycles_alpha(A, g):
    # Blender 3.x's subsurface_random_walk_remap: the single-scattering albedo its random walk
    # uses for a subsurface colour A and anisotropy g (a fit by Chiang et al. 2016, extended to g
    # by Wrenninge et al.), written out from its published coefficients.
    gp = [g ** k for k in range(8)]
    def poly(c):
        return sum(ci * gi for ci, gi in zip(c, gp))
    a = poly([1.8260523782, -1.28451056436, -1.79904629312, 9.19393289202, -22.8215585862, 32.0234874259,
              -23.6264803333, 7.21067002658])
    b = 4.98511194385 + 0.127355959438 * math.exp(poly([0, 31.1491581433, -201.847017512, 841.576016723,
                                                         -2018.09288505, 2731.71560286, -1935.41424244,
                                                         559.009054474]))
    c = poly([1.09686102424, -0.394704063468, 1.05258115941, -8.83963712726, 28.8643230661, -46.8802913581,
              38.5402837518, -12.7181042538])
    d = poly([0.496310210422, 0.360146581622, -2.15139309747, 17.8896899217, -55.2984010333, 82.065982243,
              -58.5106008578, 15.8478295021])
    e = 4.23190299701 + 0.00310603949088 * math.exp(poly([0, 76.7316253952, -594.356773233, 2448.8834203,
                                                           -5576.68528998, 7116.60171912, -4763.54467887,
                                                           1303.5318055]))
    f = poly([2.40602999408, -2.51814844609, 9.18494908356, -79.2191708682, 259.082868209, -403.613804597,
              302.85712436, -87.4370473567])
    blend = A ** 0.25
    alpha = (1 - blend) * a * math.atan(b * A) ** c + blend * d * math.atan(e * A) ** f
    return min(max(alpha, 0.0), 0.999999)


def colour_for_alpha(alpha, g):
    # The subsurface colour whose Cycles single-scattering albedo is alpha (cycles_alpha rises with
    # A); the largest colour, 1, where alpha is beyond what Cycles reaches.
    lo, hi = 0.0, 1.0
    if cycles_alpha(hi, g) <= alpha:
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if cycles_alpha(mid, g) < alpha:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def look_at(eye, target, up):
    f = (target - eye).normalized()
    r = f.cross(up).normalized()
    u = r.cross(f)
    m = Matrix.Identity(4)
    for i in range(3):
        m[i][0], m[i][1], m[i][2], m[i][3] = r[i], u[i], -f[i], eye[i]
    return m


def main():
    o = parse(sys.argv)
    with open(o["scene"]) as fh:
        sc = json.load(fh)
    base = os.path.dirname(os.path.abspath(o["scene"]))
    if sc["light"]["kind"] != "directional":
        fail(o["scene"] + ": light.kind must be directional")

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    cy.device = "CPU"
    cy.samples = o["spp"]
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.seed = o["seed"]
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.blur_glossy = 0.0
    cy.caustics_reflective = True
    cy.caustics_refractive = True
    for k in ("max_bounces", "diffuse_bounces", "glossy_bounces", "transmission_bounces", "volume_bounces",
              "transparent_max_bounces"):
        setattr(cy, k, 1024)
    cy.min_light_bounces = 0
    cy.min_transparent_bounces = 0
    if hasattr(cy, "use_light_tree"):
        cy.use_light_tree = False
    scene.render.threads_mode = "FIXED" if o["threads"] > 0 else "AUTO"
    if o["threads"] > 0:
        scene.render.threads = o["threads"]
    scene.render.resolution_x = int(sc["width"])
    scene.render.resolution_y = int(sc["height"])
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    cy.filter_width = 0.01  # box of one pixel: Lucent's pixel samples are uniform over the pixel
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.exr_codec = "ZIP"

    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world

    # The mesh in its own units and axes (no axis conversion), with the normals Lucent shades with.
    bpy.ops.wm.obj_import(filepath=os.path.join(base, sc["mesh"]), forward_axis="Y", up_axis="Z")
    obj = bpy.context.selected_objects[0]
    obj.matrix_world = Matrix.Identity(4)
    bpy.ops.object.shade_smooth()

    md = sc["medium"]
    mat = bpy.data.materials.new("medium")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    rough = math.sqrt(max(0.0, md["ggx_alpha"]))  # Blender's roughness r is GGX alpha = r^2
    ss = md["sigma_s_per_unit"]
    sa = md["sigma_a_per_unit"]
    if o["method"] == "volume":
        if md["ior"] == 1.0:  # index-matched: no boundary at all (and shadow rays pass)
            glass = nt.nodes.new("ShaderNodeBsdfTransparent")
            glass.inputs["Color"].default_value = (1, 1, 1, 1)
        else:
            glass = nt.nodes.new("ShaderNodeBsdfGlass")
            glass.distribution = "GGX"
            glass.inputs["Color"].default_value = (1, 1, 1, 1)
            glass.inputs["Roughness"].default_value = rough
            glass.inputs["IOR"].default_value = md["ior"]
        nt.links.new(glass.outputs["BSDF"], out.inputs["Surface"])
        scat = nt.nodes.new("ShaderNodeVolumeScatter")
        smax = max(max(ss), 1e-12)
        scat.inputs["Color"].default_value = (ss[0] / smax, ss[1] / smax, ss[2] / smax, 1)
        scat.inputs["Density"].default_value = smax
        scat.inputs["Anisotropy"].default_value = md["g"]
        absn = nt.nodes.new("ShaderNodeVolumeAbsorption")
        amax = max(max(sa), 1e-12)
        # Volume Absorption's colour is what passes: sigma_a = density (1 - colour).
        absn.inputs["Color"].default_value = (1 - sa[0] / amax, 1 - sa[1] / amax, 1 - sa[2] / amax, 1)
        absn.inputs["Density"].default_value = amax
        add = nt.nodes.new("ShaderNodeAddShader")
        nt.links.new(scat.outputs["Volume"], add.inputs[0])
        nt.links.new(absn.outputs["Volume"], add.inputs[1])
        nt.links.new(add.outputs["Shader"], out.inputs["Volume"])
        mat.cycles.homogeneous_volume = True
        mat.cycles.volume_sampling = "MULTIPLE_IMPORTANCE"
    else:
        p = nt.nodes.new("ShaderNodeBsdfPrincipled")
        p.subsurface_method = "RANDOM_WALK"
        st = [ss[c] + sa[c] for c in range(3)]
        if o["albedo"] == "medium":
            alb = [colour_for_alpha(ss[c] / st[c], md["g"]) for c in range(3)]
            radius = [1.0 / (ss[c] * (1.0 - md["g"]) + sa[c]) for c in range(3)]
            got = [cycles_alpha(alb[c], md["g"]) for c in range(3)]
            print("cycles_reference.py: colour %s for alpha %s (Cycles gives %s)" %
                  (["%.4f" % x for x in alb], ["%.5f" % (ss[c] / st[c]) for c in range(3)], ["%.5f" % x for x in got]))
        else:
            alb = [diffuse_albedo(ss[c] / st[c], md["ior"]) for c in range(3)]
            radius = [1 / st[0], 1 / st[1], 1 / st[2]]
        p.inputs["Base Color"].default_value = (alb[0], alb[1], alb[2], 1)
        p.inputs["Subsurface Color"].default_value = (alb[0], alb[1], alb[2], 1)
        p.inputs["Subsurface"].default_value = 1.0
        p.inputs["Subsurface Radius"].default_value = tuple(radius)
        p.inputs["Subsurface IOR"].default_value = md["ior"]
        p.inputs["Subsurface Anisotropy"].default_value = md["g"]
        p.inputs["Roughness"].default_value = rough
        p.inputs["IOR"].default_value = md["ior"]
        f0 = ((md["ior"] - 1) / (md["ior"] + 1)) ** 2
        p.inputs["Specular"].default_value = f0 / 0.08
        nt.links.new(p.outputs["BSDF"], out.inputs["Surface"])
    obj.data.materials.clear()
    obj.data.materials.append(mat)

    cam_data = bpy.data.cameras.new("camera")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.angle = math.radians(sc["camera"]["vertical_fov_deg"])
    cam_data.clip_start = 1e-3
    cam_data.clip_end = 1e4
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    c = sc["camera"]
    cam.matrix_world = look_at(Vector(c["eye"]), Vector(c["target"]), Vector(c["up"]))
    scene.camera = cam

    li = sc["light"]
    irr = li["irradiance"]
    imax = max(max(irr), 1e-12)
    sun_data = bpy.data.lights.new("lamp", type="SUN")
    sun_data.energy = imax  # a sun's strength is its irradiance at normal incidence, W/m^2
    sun_data.color = (irr[0] / imax, irr[1] / imax, irr[2] / imax)
    sun_data.angle = math.radians(2.0 * li["radius_deg"])  # the whole disc's angle
    sun_data.cycles.cast_shadow = True
    sun = bpy.data.objects.new("lamp", sun_data)
    scene.collection.objects.link(sun)
    d = Vector(li["direction"]).normalized()
    sun.rotation_mode = "QUATERNION"
    sun.rotation_quaternion = d.to_track_quat("Z", "Y")  # the sun shines along its -Z
    scene.render.filepath = os.path.abspath(o["out"])

    t0 = time.time()
    bpy.ops.render.render(write_still=True)
    seconds = time.time() - t0
    side = os.path.splitext(os.path.abspath(o["out"]))[0] + ".json"
    with open(side, "w") as fh:
        json.dump({"renderer": "Blender " + bpy.app.version_string + " Cycles (CPU)", "method": o["method"],
                   "albedo": o["albedo"],
                   "spp": o["spp"], "seed": o["seed"], "threads": scene.render.threads, "seconds": seconds,
                   "width": sc["width"], "height": sc["height"]}, fh, indent=2)
    print("cycles_reference.py: wrote %s (%s, %d spp, %.1f s)" % (o["out"], o["method"], o["spp"], seconds))


main()
