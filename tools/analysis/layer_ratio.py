# Usage: .venv/bin/python tools/analysis/layer_ratio.py REPORT tsd-tsm,tsm layers.npz
# Each technique's ratio to the reference by layer class and first-layer thickness (layers.py),
# per channel and over the channels' energy together.
import sys, mitsuba as mi, numpy as np; mi.set_variant('scalar_rgb')
d = sys.argv[1]; techs = sys.argv[2].split(',')
z = np.load(sys.argv[3]); cls, first, ss = z['cls'], z['first'], int(z['ss'])
thin = np.load(sys.argv[4]) if len(sys.argv) > 4 else None
H, W = cls.shape[0]//ss, cls.shape[1]//ss
ds = lambda m: m.reshape(H, ss, W, ss).mean((1, 3))
ld = lambda f: np.array(mi.Bitmap(f))[..., :3]
ref = ld(f'{d}/reference.exr')
groups = {'single layer': ds(cls == 1), 'several layers': ds(cls == 2)}
for lo, hi in [(0, 3), (3, 6), (6, 10), (10, 20), (20, 1e9)]:
    groups[f'single, {lo}-{hi} mm'] = ds((cls == 1) & (first >= lo) & (first < hi))
if thin is not None:
    groups['thin<10mm mask'] = thin
    groups['thin & single'] = thin * ds(cls == 1)
    groups['thin & several'] = thin * ds(cls == 2)
for t in techs:
    a = ld(f'{d}/{t}.exr')
    print(t)
    for g, m in groups.items():
        w = m.sum()
        if w < 1: continue
        r = (a * m[..., None]).sum((0, 1)) / (ref * m[..., None]).sum((0, 1))
        # and over the three channels' energy together (the README's figures)
        rall = (a * m[..., None]).sum() / (ref * m[..., None]).sum()
        print(f'  {g:22s} {w:7.1f} px  {r.round(3)}  all {rall:.3f}')
