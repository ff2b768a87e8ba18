# Usage: .venv/bin/python tools/analysis/reentry.py REF.exr ONCE.exr OFF.exr ON.exr
# The light that meets the surface twice, as a share of the reference image per channel: the
# path tracer's (REF, rendered as is, minus ONCE, rendered with --no-reentry) against what
# Lucent's interreflection adds (ON minus OFF: a technique's render with and without it). The
# references are 3x3-median-filtered first, so their fireflies do not count; over the pixels the
# reference covers.
import sys
import numpy as np, mitsuba as mi
from scipy.ndimage import median_filter
mi.set_variant('scalar_rgb')
if len(sys.argv) != 5:
    sys.exit(__doc__ or 'usage: reentry.py REF.exr ONCE.exr OFF.exr ON.exr')
raw = [np.array(mi.Bitmap(f)) for f in sys.argv[1:]]
mask = raw[0][..., 3] > 0.5
ref, once = [median_filter(r[..., :3], (3, 3, 1)) for r in raw[:2]]
off, on = [r[..., :3] for r in raw[2:]]
total = (ref * mask[..., None]).sum((0, 1))
share = lambda a, b: ((a - b) * mask[..., None]).sum((0, 1)) / total * 100
print('light that re-enters, path tracer (R G B %):', share(ref, once).round(2))
print('what interreflection adds (R G B %):        ', share(on, off).round(2))
