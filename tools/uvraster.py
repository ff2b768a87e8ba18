"""Rasterise a UV atlas into a texel grid and measure chart overlap and padding.

Used by the tests (tools/tests) and by ``unwrap.py --check``.

Conservative rasterisation
--------------------------
A texel (i, j) covers [i, i+1] x [j, j+1] in texel units (u * res, v * res); its
centre is (i + 0.5, j + 0.5). A triangle marks every texel whose centre lies
inside the triangle grown by half a texel diagonal (each edge line pushed out by
sqrt(2)/2). That is a superset of the texels the triangle touches at all, so:

* overlap: a texel marked by two different charts is reported as an overlap.
  This is conservative: two charts that only come within ~1.4 texels of each
  other are also flagged, which never happens with padding >= 2.
* padding: the gap between two charts is the smallest distance between the
  centres of a texel of one chart and a texel of another (Euclidean, in
  texels). Because the texel sets are grown, the measured gap is smaller than
  or equal to the true one, so "measured gap >= padding" is a safe check.

Chart IDs come from the atlas (xatlas charts); triangles of one chart share
texels along their edges, which is why the check works per chart, not per
triangle.
"""

from __future__ import annotations

import numpy as np

HALF_DIAG = np.sqrt(2.0) / 2.0


def rasterise_charts(uv: np.ndarray, faces: np.ndarray, chart_of_face: np.ndarray, res: int):
    """Return (labels, overlap) grids of shape (res, res).

    labels[j, i] = chart id covering texel (i, j), or -1 for empty.
    overlap[j, i] = True where two different charts mark the same texel.
    """
    uv = np.asarray(uv, dtype=np.float64) * res
    faces = np.asarray(faces)
    chart_of_face = np.asarray(chart_of_face)
    labels = np.full((res, res), -1, dtype=np.int64)
    overlap = np.zeros((res, res), dtype=bool)

    tri = uv[faces]  # (F, 3, 2)
    lo = np.floor(tri.min(axis=1) - HALF_DIAG - 0.5).astype(np.int64)
    hi = np.ceil(tri.max(axis=1) + HALF_DIAG - 0.5).astype(np.int64)
    lo = np.clip(lo, 0, res - 1)
    hi = np.clip(hi, 0, res - 1)

    # Orientation of each triangle, so edge normals point outwards.
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    sign = np.where(cross < 0, -1.0, 1.0)

    for f in range(len(faces)):
        x0, y0 = lo[f]
        x1, y1 = hi[f]
        xs = np.arange(x0, x1 + 1) + 0.5
        ys = np.arange(y0, y1 + 1) + 0.5
        px, py = np.meshgrid(xs, ys)
        inside = np.ones(px.shape, dtype=bool)
        t = tri[f]
        for k in range(3):
            p0 = t[k]
            p1 = t[(k + 1) % 3]
            ex, ey = p1 - p0
            length = np.hypot(ex, ey)
            if length == 0.0:
                # Degenerate edge: covered by the other two edges' tests and
                # the bounding box; a fully degenerate triangle marks its box.
                continue
            # Signed distance of the centre to the edge line, positive inside.
            d = sign[f] * (ex * (py - p0[1]) - ey * (px - p0[0])) / length
            inside &= d >= -HALF_DIAG
        if not inside.any():
            continue
        cid = chart_of_face[f]
        region = labels[y0:y1 + 1, x0:x1 + 1]
        ov = overlap[y0:y1 + 1, x0:x1 + 1]
        clash = inside & (region >= 0) & (region != cid)
        ov |= clash
        region[inside & (region < 0)] = cid
    return labels, overlap


def min_chart_gap(labels: np.ndarray, limit: int) -> float:
    """Smallest centre-to-centre distance (texels) between texels of different charts.

    Distances of ``limit`` or more are not resolved: the result is then ``limit``
    (or ``inf`` if there is only one chart).
    """
    from scipy.ndimage import distance_transform_edt

    res_y, res_x = labels.shape
    ids = np.unique(labels[labels >= 0])
    if len(ids) < 2:
        return float("inf")
    best = float(limit)
    for cid in ids:
        ys, xs = np.nonzero(labels == cid)
        y0 = max(ys.min() - limit, 0)
        y1 = min(ys.max() + limit + 1, res_y)
        x0 = max(xs.min() - limit, 0)
        x1 = min(xs.max() + limit + 1, res_x)
        window = labels[y0:y1, x0:x1]
        others = (window >= 0) & (window != cid)
        if not others.any():
            continue
        dist = distance_transform_edt(window != cid)
        d = float(dist[others].min())
        best = min(best, d)
    return best
