"""tools/unwrap.py on the Stanford bunny (no UVs) and on broken inputs."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from conftest import RES, TOOLS, read_obj_arrays
import uvraster


@pytest.fixture(scope="module")
def result(bunny):
    pos, uv, fv, ft = read_obj_arrays(bunny["out"])
    return dict(pos=pos, uv=uv, fv=fv, ft=ft, **bunny)


@pytest.fixture(scope="module")
def raster(result):
    return uvraster.rasterise_charts(result["uv"], result["ft"], result["charts"], RES)


def test_every_face_has_uvs_in_unit_square(result):
    assert (result["ft"] >= 0).all(), "some face corners have no vt"
    used = result["uv"][result["ft"].ravel()]
    assert np.isfinite(used).all()
    assert used.min() >= 0.0 and used.max() <= 1.0, (used.min(), used.max())


def test_positions_unchanged(result):
    src_pos, _, src_fv, _ = read_obj_arrays(result["src"])
    assert result["pos"].shape == src_pos.shape
    assert np.abs(result["pos"] - src_pos).max() <= 1e-6
    # Same set of positions, and every face still uses the same corners.
    assert np.array_equal(np.unique(np.round(result["pos"], 6), axis=0),
                          np.unique(np.round(src_pos, 6), axis=0))
    assert np.array_equal(result["fv"], src_fv)


def test_no_overlapping_charts(result, raster):
    labels, overlap = raster
    assert len(result["charts"]) == len(result["ft"])
    assert len(np.unique(labels[labels >= 0])) == len(np.unique(result["charts"])) > 1
    assert not overlap.any(), f"{int(overlap.sum())} texels covered by two charts"


def test_padding_between_charts(result, raster):
    labels, _ = raster
    pad = result["padding"]
    # 3 sigma of the widest skin Gaussian (8.17 mm) at the bunny's texel size is tens of texels.
    assert pad >= 20, result["report"]
    gap = uvraster.min_chart_gap(labels, pad + 2)
    assert gap >= pad, f"charts only {gap:.1f} texels apart, {pad} requested"


def test_padding_covers_blur_footprint_in_mm(result):
    # Mean texel size after packing, from the written file: sqrt(area_mm2 / uv_area_texels2).
    import unwrap

    pos_mm = result["pos"] * 50.0
    area3 = unwrap.triangle_areas(pos_mm, result["fv"]).sum()
    area_uv = unwrap.triangle_areas(result["uv"] * RES, result["ft"]).sum()
    texel_mm = np.sqrt(area3 / area_uv)
    assert result["padding"] * texel_mm >= result["default_padding_mm"]


def test_report(result):
    rep = result["report"]
    for word in ("charts", "utilisation", "stretch mean", "max"):
        assert word in rep, rep


def test_overlap_check_detects_overlap():
    # Two charts, the second a copy of the first shifted by 0.5 texel: must be flagged.
    uv = np.array([[0.1, 0.1], [0.3, 0.1], [0.1, 0.3]])
    uv = np.vstack([uv, uv + 0.5 / RES])
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    _, overlap = uvraster.rasterise_charts(uv, faces, np.array([0, 1]), RES)
    assert overlap.any()
    labels, overlap = uvraster.rasterise_charts(uv[:3].tolist() + (uv[:3] + [0.5, 0]).tolist(),
                                               faces, np.array([0, 1]), RES)
    assert not overlap.any()
    assert uvraster.min_chart_gap(labels, 8) == 8  # far apart: capped at the limit
    labels, _ = uvraster.rasterise_charts(uv[:3].tolist() + (uv[:3] + [0.2 + 5 / RES, 0]).tolist(),
                                         faces, np.array([0, 1]), RES)
    assert 2 <= uvraster.min_chart_gap(labels, 16) < 6


BROKEN = {
    "garbage.obj": ("v 1 2 x\nf 1 2 3\n", "bad 'v' line"),
    "nofaces.obj": ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
    "nan.obj": ("v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n", "not finite"),
    "badindex.obj": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "out of range"),
    "broken.glb": ("glTF this is not a binary gltf", "cannot read mesh"),
    "broken.ply": ("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n", "cannot read mesh"),
}


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_broken_input_one_line_error(tmp_path, name):
    text, expect = BROKEN[name]
    src = tmp_path / name
    src.write_text(text)
    proc = subprocess.run([sys.executable, str(TOOLS / "unwrap.py"), str(src),
                           str(tmp_path / "out.obj"), "--quiet"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    err = proc.stderr.strip()
    assert "Traceback" not in proc.stderr
    assert len(err.splitlines()) == 1, err
    assert name in err and expect in err, err
    assert not (tmp_path / "out.obj").exists()


def test_small_mesh_roundtrip_with_materials(tmp_path):
    """A cube with normals and two materials: normals and usemtl survive, MTL is copied."""
    (tmp_path / "cube.mtl").write_text("newmtl red\nKd 1 0 0\nmap_Kd tex/red.png\n"
                                       "newmtl blue\nKd 0 0 1\n")
    v = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    quads = [(1, 2, 4, 3), (5, 7, 8, 6), (1, 5, 6, 2), (3, 4, 8, 7), (1, 3, 7, 5), (2, 6, 8, 4)]
    lines = ["mtllib cube.mtl"] + [f"v {a} {b} {c}" for a, b, c in v] + ["vn 0 0 1"]
    lines.append("usemtl red")
    lines += [f"f {q[0]}//1 {q[1]}//1 {q[2]}//1 {q[3]}//1" for q in quads[:3]]
    lines.append("usemtl blue")
    lines += [f"f {q[0]}//1 {q[1]}//1 {q[2]}//1 {q[3]}//1" for q in quads[3:]]
    (tmp_path / "cube.obj").write_text("\n".join(lines) + "\n")
    out = tmp_path / "out" / "cube_uv.obj"
    proc = subprocess.run([sys.executable, str(TOOLS / "unwrap.py"), str(tmp_path / "cube.obj"),
                           str(out), "--padding-texels", "4", "--resolution", "256", "--quiet"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    assert "mtllib cube_uv.mtl" in text and "usemtl red" in text and "usemtl blue" in text
    faces = [ln for ln in text.splitlines() if ln.startswith("f ")]
    assert len(faces) == 12 and all(c.count("/") == 2 for f in faces for c in f.split()[1:])
    assert text.index("usemtl blue") > text.index(faces[5])
    mtl = out.with_suffix(".mtl").read_text()
    assert "newmtl red" in mtl and "map_Kd ../tex/red.png" in mtl
