# Usage: .venv/bin/python tools/analysis/by_cosine.py ref/SCENE/scene.xml ref/SCENE/report TECHNIQUE...
# (an exported scene and its `lucent compare` report; the first light must be directional).
# Each technique's ratio to the reference per channel, over the fully covered pixels lit by the
# first light (unshadowed, n.l > 0 in all 4x4 sub-samples), binned by the pixel's mean n.l: how
# the error grows towards the terminator (scenes/compare/skin-sphere.toml).
import os, sys
import numpy as np, mitsuba as mi, drjit as dr
sys.path.insert(0, os.path.dirname(__file__))
from camera_rays import first_hits, SS as ss
if len(sys.argv) < 4:
    sys.exit(__doc__ or 'usage: by_cosine.py SCENE.xml REPORT TECHNIQUE...')
xml, rep, techs = sys.argv[1], sys.argv[2], sys.argv[3:]
sc, si, ray, W, H, valid, n, tl = first_hits(xml)
tlv = mi.Vector3f(tl)
ndl = np.array(dr.dot(n, tlv))
occluded = np.array(sc.ray_intersect(mi.Ray3f(si.p + n * 1e-2, tlv)).is_valid())
lit = valid & ~occluded & (ndl > 0)
per_pixel = lambda a: a.reshape(H, ss, W, ss).mean((1, 3))
full = per_pixel(lit.reshape(H * ss, W * ss).astype(float)) > 0.99
ndl_px = per_pixel(np.where(lit, ndl, 0).reshape(H * ss, W * ss))
load = lambda f: np.array(mi.Bitmap(f))[..., :3]
ref = load(f'{rep}/reference.exr')
bins = [(0.0, 0.1), (0.1, 0.2), (0.2, 0.35), (0.35, 0.5), (0.5, 0.7), (0.7, 1.01)]
for t in techs:
    img = load(f'{rep}/{t}.exr')
    print(t)
    for lo, hi in bins:
        m = full & (ndl_px >= lo) & (ndl_px < hi)
        if m.sum() < 5:
            continue
        r = img[m].sum(0) / ref[m].sum(0)
        print(f'  n.l {lo:.2f}-{hi:.2f}: {int(m.sum()):5d} px  R G B {r[0]:.3f} {r[1]:.3f} {r[2]:.3f}  mean {r.mean():.3f}')
