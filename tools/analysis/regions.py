# Usage: .venv/bin/python tools/analysis/regions.py ref/SCENE/scene.xml ref/SCENE/report [r|g|b]
# (an exported scene and its `lucent compare` report; the first light must be directional;
# energy is the mean over R, G, B, or the one channel given).
# Splits an image into regions by the surface's relation to the (first, directional) light, with
# Mitsuba ray casts on the exported scene, and reports each region's share of the reference's
# energy and each technique's ratio to the reference there, and its share of the total deficit.
import os, sys
import numpy as np, mitsuba as mi, drjit as dr
sys.path.insert(0, os.path.dirname(__file__))
from camera_rays import first_hits, SS as ss
xml, rep = sys.argv[1], sys.argv[2]
channel = sys.argv[3] if len(sys.argv) > 3 else None
if channel not in (None, 'r', 'g', 'b'):
    sys.exit(f'regions.py: the channel is r, g or b, not {channel!r}')
energy = (lambda a: a[..., :3].mean(-1)) if channel is None else (lambda a: a[..., 'rgb'.index(channel)])
sc, si, ray, W, H, valid, n, tl = first_hits(xml)
u = np.zeros(len(valid))
tl = mi.Vector3f(tl)
ndl = np.array(dr.dot(n, tl))
occl = np.array(sc.ray_intersect(mi.Ray3f(si.p + n * 1e-2, tl)).is_valid())
# thickness behind the point along -n (thin parts)
t2 = sc.ray_intersect(mi.Ray3f(si.p - n * 1e-2, -n))
thick = np.where(np.array(t2.is_valid()), np.array(t2.t), np.inf)
cls = np.full(len(u), -1)
cls[valid & (ndl > 0.2) & ~occl] = 0
cls[valid & (ndl > 0) & (ndl <= 0.2) & ~occl] = 1
cls[valid & (ndl > 0) & occl] = 2
cls[valid & (ndl <= 0) & (thick < 10)] = 3
cls[valid & (ndl <= 0) & (thick >= 10)] = 4
names = ['lit (n.l > 0.2)', 'terminator (0 < n.l < 0.2)', 'cast shadow', 'facing away, < 10 mm thick', 'facing away, thick']
frac = [(cls == c).reshape(H*ss, W*ss).reshape(H, ss, W, ss).mean((1, 3)) for c in range(5)]
ld = lambda f: np.array(mi.Bitmap(f))
a4 = ld(f'{rep}/reference.exr'); ref = energy(a4)
cov = None
tot = ref.sum()
print(f'{rep}: regions by pixel coverage; energy = ' + ('mean over RGB' if channel is None else f'channel {channel}'))
techs = [t for t in ['baseline', 'tsd', 'tsd-tsm', 'tsm', 'splat', 'splat-hier'] if __import__('os').path.exists(f'{rep}/{t}.exr')]
imgs = {t: energy(ld(f'{rep}/{t}.exr')) for t in techs}
print('%-28s %6s %6s ' % ('region', 'pixels', 'ref E') + ' '.join('%10s' % t for t in techs))
for c in range(5):
    m = frac[c]; e = (ref * m).sum()
    row = '%-28s %6.0f %5.1f%% ' % (names[c], m.sum(), 100 * e / tot)
    for t in techs:
        a = (imgs[t] * m).sum()
        row += ' %4.2f(%+3.0f)' % (a / max(e, 1e-9), 100 * (a - e) / tot)
    print(row)
print('(in brackets: the deficit as % of the reference total)')
q = np.quantile(ref[frac[0] > 0.99], 0.97)
hi = (frac[0] > 0.99) & (ref > q)
rest = frac[0] * ~hi
for nm, m in [('lit, brightest 3 %', hi.astype(float)), ('lit, the rest', rest)]:
    e = (ref * m).sum(); row = '%-28s %6.0f %5.1f%% ' % (nm, m.sum(), 100 * e / tot)
    for t in techs:
        a = (imgs[t] * m).sum(); row += ' %4.2f(%+3.0f)' % (a / max(e, 1e-9), 100 * (a - e) / tot)
    print(row)
