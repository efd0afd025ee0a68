# Per view-angle bin: the mean luminance of the fully covered pixels of a sphere (radius 1 at the
# origin) in each image, beside the microfacet model's E F(o.h) D(h) G2(o, l) / (4 n.o) at the
# pixels' centres (exact dielectric Fresnel, Trowbridge-Reitz D, Smith's height-correlated G2).
# For a sphere whose inside absorbs everything, that is all it sends back. Run by
# scripts/cycles-glint.sh:  blender -b --factory-startup -P glint_bins.py -- SCENE.json IMG.exr ...
import bpy, sys, json, math, os
a = sys.argv[sys.argv.index("--")+1:]
sc = json.load(open(a[0])); imgs = a[1:]
alpha = sc["medium"]["ggx_alpha"]; ior = sc["medium"]["ior"]; E = sc["light"]["irradiance"][1]
W, H = sc["width"], sc["height"]
def norm(v): l = math.sqrt(sum(x*x for x in v)); return [x/l for x in v]
def dot(p, q): return sum(x*y for x, y in zip(p, q))
def cross(p, q): return [p[1]*q[2]-p[2]*q[1], p[2]*q[0]-p[0]*q[2], p[0]*q[1]-p[1]*q[0]]
eye = sc["camera"]["eye"]; tgt = sc["camera"]["target"]; up = sc["camera"]["up"]
f = norm([t-e for t, e in zip(tgt, eye)]); r = norm(cross(f, up)); u = cross(r, f)
th = math.tan(math.radians(sc["camera"]["vertical_fov_deg"]) / 2); asp = W / H
l = norm(sc["light"]["direction"])
def fres(c):
    s2 = 1 - c*c; st2 = s2/(ior*ior)
    if st2 >= 1: return 1.0
    ct = math.sqrt(1-st2); rs = (c-ior*ct)/(c+ior*ct); rp = (ior*c-ct)/(ior*c+ct); return 0.5*(rs*rs+rp*rp)
def D(c): a2 = alpha*alpha; t = c*c*(a2-1)+1; return a2/(math.pi*t*t)
def Lam(c): c = max(c, 1e-6); return 0.5*(-1+math.sqrt(1+alpha*alpha*(1-c*c)/(c*c)))
pix = []
for name in imgs:
    im = bpy.data.images.load(os.path.abspath(name)); pix.append(im.pixels[:])
bins = [0, 60, 70, 75, 80, 85, 90]
acc = [[0.0]*(len(imgs)+1) for _ in bins[1:]]; cnt = [0]*(len(bins)-1)
for y in range(H):
    for x in range(W):
        nx = ((x+0.5)/W*2-1)*th*asp; ny = (1-(y+0.5)/H*2)*th
        d = norm([f[i]+nx*r[i]+ny*u[i] for i in range(3)])
        b = dot(eye, d); c = dot(eye, eye)-1; disc = b*b-c
        if disc <= 0: continue
        t = -b-math.sqrt(disc); p = [eye[i]+t*d[i] for i in range(3)]; n = norm(p); wo = [-v for v in d]
        co = dot(n, wo); cl = dot(n, l)
        idx = ((H-1-y)*W+x)*4
        if any(px[idx+3] < 0.999 for px in pix): continue
        val = 0.0
        if cl > 0 and co > 0:
            h = norm([wo[i]+l[i] for i in range(3)])
            val = E*fres(dot(wo, h))*D(dot(n, h))/(1+Lam(co)+Lam(cl))/(4*co)
        ang = math.degrees(math.acos(max(-1, min(1, co))))
        for k in range(len(bins)-1):
            if bins[k] <= ang < bins[k+1]:
                cnt[k] += 1; acc[k][0] += val
                for j, px in enumerate(pix): acc[k][j+1] += 0.2126*px[idx]+0.7152*px[idx+1]+0.0722*px[idx+2]
print("view angle | pixels | model | " + " | ".join(imgs))
for k in range(len(bins)-1):
    if cnt[k]: print("%d-%d | %d | " % (bins[k], bins[k+1], cnt[k]) + " | ".join("%.5f" % (v/cnt[k]) for v in acc[k]))
