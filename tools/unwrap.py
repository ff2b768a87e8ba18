#!/usr/bin/env python3
"""Give a mesh a new UV set with xatlas, padded for Lucent's texture-space blurs.

    .venv/bin/python tools/unwrap.py IN OUT.obj [--scale MM_PER_UNIT]
        [--resolution 1024] [--padding-mm MM | --padding-texels N]

Reads OBJ, PLY or glTF/GLB. Writes OBJ + MTL (OUT with suffix .mtl) with the
new UVs as the only ``vt`` set. Positions (``v``) and normals (``vn``) are
written unchanged and in the same order; faces keep their order and their
``usemtl`` material. Texture maps of the input that were made for the *old*
UVs stay in the MTL but no longer line up with the new UVs.

Padding
-------
Charts are packed into one RES x RES atlas so that the centre-to-centre
distance between texels of two different charts is at least PAD texels; a
blur whose radius is below PAD texels never reads another chart.

* ``--padding-texels N``: PAD = N.
* ``--padding-mm MM`` (default: the skin set's widest blur footprint, 3 sigma
  of the Gaussian with variance 7.41 mm^2, i.e. 3 * 2.722 = 8.17 mm):
  PAD = ceil(MM / texel_mm), where texel_mm is the mesh's mean size of a
  texel in mm *after packing*: sqrt(surface area in mm^2 / UV area in
  texels^2). Packing changes texel_mm, so the tool starts from the estimate
  texel_mm ~= sqrt(area / (utilisation * RES^2)) with utilisation 0.6,
  packs, measures texel_mm, and repacks with the new PAD until the padding it
  packed with is at least the padding the measured texel size needs.
  Mesh units are converted to mm with ``--scale`` (mm per mesh unit).

xatlas pads each chart by p texels on every side, so the gap between two
charts is about 2p (a little less across diagonals): the tool asks xatlas for
p = ceil(PAD / 2) + 1 and then checks
the result by conservative rasterisation (tools/uvraster.py) unless
``--no-check``.

Report: chart count, atlas utilisation (texels covered by charts / all texels),
and stretch as mm per texel: the area-weighted mean over the atlas and the
maximum over triangles of the longest mm distance one texel step spans (the
larger singular value of the texel -> mm map).

Errors (unreadable file, no faces, non-finite vertices, bad indices) are
printed as one line ``unwrap: error: FILE: problem`` with exit status 2.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SKIN_WIDEST_VARIANCE_MM2 = 7.41
BLUR_REACH_SIGMAS = 3.0
DEFAULT_PADDING_MM = BLUR_REACH_SIGMAS * math.sqrt(SKIN_WIDEST_VARIANCE_MM2)  # 8.17 mm
INITIAL_UTILISATION = 0.6
PROGRESS_MIN_FACES = 20000


class UnwrapError(Exception):
    """A problem with the input or the result, reported as one line."""


@dataclass
class Mesh:
    positions: np.ndarray  # (N, 3) float64
    faces: np.ndarray  # (F, 3) int64, indices into positions
    normals: np.ndarray | None = None  # (M, 3)
    face_normals_idx: np.ndarray | None = None  # (F, 3) indices into normals
    face_material: np.ndarray | None = None  # (F,) index into materials, -1 = none
    materials: list[str] = field(default_factory=list)
    mtllibs: list[str] = field(default_factory=list)


# --------------------------------------------------------------------- reading


def _obj_index(token: str, count: int, lineno: int, what: str) -> int:
    try:
        i = int(token)
    except ValueError:
        raise UnwrapError(f"line {lineno}: bad {what} index {token!r}") from None
    if i < 0:
        i = count + i
    else:
        i -= 1
    if not 0 <= i < count:
        raise UnwrapError(f"line {lineno}: {what} index {token} out of range (have {count})")
    return i


def read_obj(path: Path) -> Mesh:
    positions: list[list[float]] = []
    normals: list[list[float]] = []
    faces: list[tuple[int, int, int]] = []
    fnorm: list[tuple[int, int, int]] = []
    fmat: list[int] = []
    materials: list[str] = []
    mtllibs: list[str] = []
    current = -1
    any_normal_missing = False
    with open(path, "r", encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, 1):
            if not line or line[0] == "#":
                continue
            parts = line.split()
            if not parts:
                continue
            tag = parts[0]
            try:
                if tag == "v":
                    positions.append([float(x) for x in parts[1:4]])
                    if len(positions[-1]) != 3:
                        raise ValueError
                elif tag == "vn":
                    normals.append([float(x) for x in parts[1:4]])
                    if len(normals[-1]) != 3:
                        raise ValueError
            except ValueError:
                raise UnwrapError(f"line {lineno}: bad '{tag}' line") from None
            if tag == "f":
                corners = parts[1:]
                if len(corners) < 3:
                    raise UnwrapError(f"line {lineno}: face with fewer than 3 corners")
                pv = []
                pn = []
                for c in corners:
                    fields = c.split("/")
                    pv.append(_obj_index(fields[0], len(positions), lineno, "vertex"))
                    if len(fields) >= 3 and fields[2]:
                        pn.append(_obj_index(fields[2], len(normals), lineno, "normal"))
                    else:
                        pn.append(-1)
                for k in range(1, len(pv) - 1):  # fan triangulation
                    faces.append((pv[0], pv[k], pv[k + 1]))
                    fnorm.append((pn[0], pn[k], pn[k + 1]))
                    fmat.append(current)
                    if -1 in fnorm[-1]:
                        any_normal_missing = True
            elif tag == "usemtl":
                name = line.strip()[len("usemtl"):].strip() or "default"
                if name not in materials:
                    materials.append(name)
                current = materials.index(name)
            elif tag == "mtllib":
                mtllibs.extend(parts[1:])
    mesh = Mesh(
        positions=np.asarray(positions, dtype=np.float64).reshape(-1, 3),
        faces=np.asarray(faces, dtype=np.int64).reshape(-1, 3),
        face_material=np.asarray(fmat, dtype=np.int64),
        materials=materials,
        mtllibs=mtllibs,
    )
    if normals and faces and not any_normal_missing:
        mesh.normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        mesh.face_normals_idx = np.asarray(fnorm, dtype=np.int64).reshape(-1, 3)
    return mesh


def read_trimesh(path: Path) -> Mesh:
    """PLY, glTF, GLB (and anything else trimesh reads), node transforms applied."""
    import trimesh

    scene = trimesh.load(str(path), force="scene", process=False)
    parts = []
    materials: list[str] = []
    for node in scene.graph.nodes_geometry:
        transform, geom_name = scene.graph[node]
        geom = scene.geometry[geom_name]
        if not isinstance(geom, trimesh.Trimesh):
            continue
        has_normals = "vertex_normals" in geom._cache
        g = geom.copy()
        g.apply_transform(transform)
        mat = getattr(getattr(g, "visual", None), "material", None)
        name = getattr(mat, "name", None) or geom_name or "default"
        if name not in materials:
            materials.append(name)
        parts.append((g, has_normals, materials.index(name)))
    if not parts:
        raise UnwrapError("no triangle mesh in file")
    pos, fac, nrm, fmat = [], [], [], []
    base = 0
    all_normals = all(p[1] for p in parts)
    for g, _, mi in parts:
        pos.append(np.asarray(g.vertices, dtype=np.float64))
        fac.append(np.asarray(g.faces, dtype=np.int64) + base)
        if all_normals:
            nrm.append(np.asarray(g.vertex_normals, dtype=np.float64))
        fmat.append(np.full(len(g.faces), mi, dtype=np.int64))
        base += len(g.vertices)
    mesh = Mesh(
        positions=np.concatenate(pos),
        faces=np.concatenate(fac),
        face_material=np.concatenate(fmat),
        materials=materials,
    )
    if all_normals:
        mesh.normals = np.concatenate(nrm)
        mesh.face_normals_idx = mesh.faces.copy()
    return mesh


def read_mesh(path: Path) -> Mesh:
    if not path.is_file():
        raise UnwrapError("no such file")
    ext = path.suffix.lower()
    try:
        if ext == ".obj":
            mesh = read_obj(path)
        elif ext in (".ply", ".gltf", ".glb"):
            mesh = read_trimesh(path)
        else:
            raise UnwrapError(f"unsupported format {ext!r} (use .obj, .ply, .gltf or .glb)")
    except UnwrapError:
        raise
    except Exception as exc:  # trimesh and friends raise anything
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UnwrapError(f"cannot read mesh: {msg}") from None
    validate(mesh)
    return mesh


def validate(mesh: Mesh) -> None:
    if len(mesh.faces) == 0:
        raise UnwrapError("mesh has no faces")
    if len(mesh.positions) == 0:
        raise UnwrapError("mesh has no vertices")
    bad = ~np.isfinite(mesh.positions).all(axis=1)
    if bad.any():
        first = int(np.nonzero(bad)[0][0])
        raise UnwrapError(f"{int(bad.sum())} vertices are not finite (first: vertex {first + 1})")
    if mesh.faces.min() < 0 or mesh.faces.max() >= len(mesh.positions):
        raise UnwrapError("face index out of range")
    if mesh.normals is not None and not np.isfinite(mesh.normals).all():
        raise UnwrapError("normals are not finite")
    area = triangle_areas(mesh.positions, mesh.faces).sum()
    if not area > 0:
        raise UnwrapError("mesh has zero surface area")


# --------------------------------------------------------------------- geometry


def triangle_areas(p: np.ndarray, f: np.ndarray) -> np.ndarray:
    t = p[f]
    if p.shape[1] == 2:
        e1 = t[:, 1] - t[:, 0]
        e2 = t[:, 2] - t[:, 0]
        return 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)


def stretch_mm_per_texel(pos_mm: np.ndarray, uv_texels: np.ndarray, faces: np.ndarray,
                         final_vmap: np.ndarray):
    """Per-triangle largest singular value of the texel -> mm map, and area-weighted mean."""
    p = pos_mm[final_vmap][faces]  # (F, 3, 3)
    t = uv_texels[faces]  # (F, 3, 2)
    dp = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], axis=2)  # (F, 3, 2)
    dt = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]], axis=2)  # (F, 2, 2)
    det = dt[:, 0, 0] * dt[:, 1, 1] - dt[:, 0, 1] * dt[:, 1, 0]
    ok = np.abs(det) > 1e-12
    inv = np.zeros_like(dt)
    inv[ok, 0, 0] = dt[ok, 1, 1] / det[ok]
    inv[ok, 1, 1] = dt[ok, 0, 0] / det[ok]
    inv[ok, 0, 1] = -dt[ok, 0, 1] / det[ok]
    inv[ok, 1, 0] = -dt[ok, 1, 0] / det[ok]
    jac = dp @ inv  # (F, 3, 2): mm per texel along u and v
    sv = np.linalg.svd(jac[ok], compute_uv=False)[:, 0]
    area3 = triangle_areas(pos_mm[final_vmap], faces).sum()
    area_uv = triangle_areas(uv_texels, faces).sum()
    mean = math.sqrt(area3 / area_uv) if area_uv > 0 else float("inf")
    return mean, float(sv.max()) if len(sv) else float("inf")


# --------------------------------------------------------------------- xatlas


class Progress:
    """A tqdm stage bar; a heartbeat thread keeps the clock moving in long steps."""

    def __init__(self, enabled: bool):
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(desc="unwrap", unit="step", file=sys.stderr,
                            bar_format="unwrap: step {n_fmt} [{elapsed}] {desc}")
            self._stop = threading.Event()
            self._thread = threading.Thread(target=self._beat, daemon=True)
            self._thread.start()

    def _beat(self):
        while not self._stop.wait(0.5):
            self.bar.refresh()

    def stage(self, text: str):
        if self.bar is not None:
            self.bar.set_description_str(text)

    def step(self, n: int = 1):
        if self.bar is not None:
            self.bar.update(n)

    def close(self):
        if self.bar is not None:
            self._stop.set()
            self._thread.join()
            self.bar.close()


@dataclass
class Result:
    uv: np.ndarray  # (V, 2) in [0, 1]
    faces: np.ndarray  # (F, 3) into uv
    vmap: np.ndarray  # (V,) uv vertex -> input position index
    chart_of_face: np.ndarray  # (F,)
    charts: int
    utilisation: float
    padding_texels: int
    xatlas_padding: int
    texel_mm_mean: float
    texel_mm_max: float
    resolution: int


def compute_charts(mesh: Mesh):
    """xatlas chart computation + parameterisation, UVs returned in mesh units."""
    import xatlas

    atlas = xatlas.Atlas()
    atlas.add_mesh(mesh.positions.astype(np.float32), mesh.faces.astype(np.uint32))
    area = triangle_areas(mesh.positions, mesh.faces).sum()
    tpu = 1024.0 / math.sqrt(area)  # any scale works; only the chart shapes are kept
    po = xatlas.PackOptions()
    po.resolution = 0
    po.padding = 1
    po.texels_per_unit = tpu
    atlas.generate(pack_options=po)
    vmap, faces, uv = atlas[0]
    if len(faces) != len(mesh.faces):
        raise UnwrapError(f"xatlas returned {len(faces)} faces for {len(mesh.faces)}")
    uv_units = uv.astype(np.float64) * np.array([atlas.width, atlas.height]) / tpu
    return vmap.astype(np.int64), faces.astype(np.int64), uv_units


def pack(uv_units: np.ndarray, faces: np.ndarray, res: int, tpu: float, xpad: int):
    import xatlas

    atlas = xatlas.Atlas()
    atlas.add_uv_mesh(uv_units.astype(np.float32), faces.astype(np.uint32))
    po = xatlas.PackOptions()
    po.resolution = res
    po.padding = xpad
    po.texels_per_unit = tpu
    po.bilinear = True
    atlas.generate(pack_options=po)
    return atlas


def pack_largest(uv_units, faces, res, tpu_guess, xpad, progress):
    """Largest texels-per-unit (within ~1%) that still fits one RES x RES atlas."""
    fits_tpu, fits_atlas = None, None
    fail_tpu = None
    tpu = tpu_guess
    for _ in range(40):
        atlas = pack(uv_units, faces, res, tpu, xpad)
        if atlas.atlas_count == 1 and atlas.width <= res and atlas.height <= res:
            fits_tpu, fits_atlas = tpu, atlas
        else:
            fail_tpu = tpu
        if fits_tpu is not None and fail_tpu is not None:
            if fail_tpu / fits_tpu < 1.01:
                break
            tpu = math.sqrt(fits_tpu * fail_tpu)
        elif fits_tpu is None:
            tpu *= 0.85
        else:
            tpu *= 1.15
    if fits_atlas is None:
        raise UnwrapError(f"charts do not fit one {res}x{res} atlas with padding {xpad}")
    return fits_tpu, fits_atlas


def unwrap(mesh: Mesh, resolution: int = 1024, scale: float = 1.0,
           padding_mm: float | None = None, padding_texels: int | None = None,
           progress: Progress | None = None) -> Result:
    progress = progress or Progress(False)
    area_units = triangle_areas(mesh.positions, mesh.faces).sum()
    area_mm = area_units * scale * scale

    progress.stage("computing charts (xatlas)")
    vmap1, faces1, uv_units = compute_charts(mesh)
    progress.step()

    res = resolution
    tpu = res * math.sqrt(INITIAL_UTILISATION / area_units)
    if padding_texels is not None:
        pad = int(padding_texels)
    else:
        if padding_mm is None:
            padding_mm = DEFAULT_PADDING_MM
        texel_mm_est = math.sqrt(area_mm / (INITIAL_UTILISATION * res * res))
        pad = max(1, math.ceil(padding_mm / texel_mm_est))

    def run(pad_texels, tpu_guess):
        xpad = math.ceil(pad_texels / 2) + 1  # +1: diagonal gaps come out slightly under 2p
        progress.stage(f"packing, padding {pad_texels} texels")
        tpu_fit, atlas = pack_largest(uv_units, faces1, res, tpu_guess, xpad, progress)
        progress.step()
        vm2, f2, uv2 = atlas[0]
        uv2 = uv2.astype(np.float64)
        vm2 = vm2.astype(np.int64)
        f2 = f2.astype(np.int64)
        final_vmap = vmap1[vm2]
        uv_tex = uv2 * res
        mean, mx = stretch_mm_per_texel(mesh.positions * scale, uv_tex, f2, final_vmap)
        return dict(tpu=tpu_fit, atlas=atlas, uv=uv2, faces=f2, vmap=final_vmap,
                    mean=mean, max=mx, pad=pad_texels, xpad=xpad)

    best = run(pad, tpu)
    if padding_texels is None:
        def need_of(r):
            return max(1, math.ceil(padding_mm / r["mean"]))

        # Grow the padding until the texel size measured after packing asks for no more.
        for _ in range(8):
            if need_of(best) <= best["pad"]:
                break
            best = run(need_of(best), best["tpu"])
        if need_of(best) > best["pad"]:
            raise UnwrapError(f"padding did not converge ({best['pad']} texels, "
                              f"need {need_of(best)})")
        # The estimate may over-pad: bisect down between what it needs and what it has.
        lo = need_of(best) - 1  # largest padding not known to be enough
        for _ in range(4):
            if best["pad"] - lo <= 1:
                break
            mid = (lo + best["pad"]) // 2
            trial = run(mid, best["tpu"])
            if need_of(trial) <= mid:
                best = trial
            else:
                lo = mid

    atlas = best["atlas"]
    n_charts = atlas.get_mesh_chart_count(0)
    chart_of_face = np.full(len(best["faces"]), -1, dtype=np.int64)
    for c in range(n_charts):
        chart_of_face[np.asarray(atlas.get_mesh_chart(0, c).faces, dtype=np.int64)] = c
    if (chart_of_face < 0).any():
        raise UnwrapError(f"{int((chart_of_face < 0).sum())} faces were left out of every chart")
    return Result(uv=best["uv"], faces=best["faces"], vmap=best["vmap"],
                  chart_of_face=chart_of_face, charts=n_charts,
                  utilisation=float(atlas.utilization), padding_texels=best["pad"],
                  xatlas_padding=best["xpad"], texel_mm_mean=best["mean"],
                  texel_mm_max=best["max"], resolution=res)


# --------------------------------------------------------------------- writing


def write_mtl(mesh: Mesh, src: Path, out_mtl: Path) -> None:
    """Copy the input's MTL (map paths rebased to the output folder) or write a minimal one."""
    import shlex  # noqa: F401  (paths with spaces are left as they are)

    lines: list[str] = [f"# written by tools/unwrap.py from {src.name}\n"]
    defined: set[str] = set()
    map_keys = ("map_", "bump", "disp", "decal", "refl", "norm")
    for lib in mesh.mtllibs:
        lib_path = src.parent / lib
        if not lib_path.is_file():
            continue
        for line in lib_path.read_text(encoding="utf-8", errors="replace").splitlines():
            parts = line.split()
            if parts and parts[0] == "newmtl" and len(parts) > 1:
                defined.add(line.strip()[len("newmtl"):].strip())
            if parts and parts[0].lower().startswith(map_keys) and len(parts) > 1:
                tex = parts[-1]
                tex_src = (lib_path.parent / tex)
                if not os.path.isabs(tex):
                    rel = os.path.relpath(tex_src, out_mtl.parent)
                    line = line.rstrip()[: len(line.rstrip()) - len(tex)] + rel.replace(os.sep, "/")
            lines.append(line.rstrip() + "\n")
    for name in mesh.materials or ["default"]:
        if name not in defined:
            lines.append(f"\nnewmtl {name}\nKd 0.8 0.8 0.8\nKs 0 0 0\nNs 1\nillum 1\n")
    out_mtl.write_text("".join(lines), encoding="utf-8")


def write_obj(mesh: Mesh, res: Result, src: Path, out: Path, note: str) -> None:
    out_mtl = out.with_suffix(".mtl")
    write_mtl(mesh, src, out_mtl)
    F = len(res.faces)
    with open(out, "w", encoding="utf-8") as fh:
        fh.write(f"# written by tools/unwrap.py from {src.name}\n# {note}\n")
        fh.write(f"mtllib {out_mtl.name}\n")
        fh.write("".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in mesh.positions))
        fh.write("".join(f"vt {u:.8f} {v:.8f}\n" for u, v in res.uv))
        if mesh.normals is not None:
            fh.write("".join(f"vn {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in mesh.normals))
        # res.faces[i] is face i of the input (xatlas keeps face order).
        pos = res.vmap[res.faces] + 1
        uvi = res.faces + 1
        nrm = mesh.face_normals_idx + 1 if mesh.normals is not None else None
        mats = mesh.face_material if mesh.face_material is not None else np.full(F, -1)
        names = mesh.materials or ["default"]
        current = None
        out_lines = []
        for i in range(F):
            m = names[mats[i]] if mats[i] >= 0 else names[0]
            if m != current:
                out_lines.append(f"usemtl {m}\n")
                current = m
            if nrm is None:
                out_lines.append("f %d/%d %d/%d %d/%d\n" % (pos[i, 0], uvi[i, 0], pos[i, 1],
                                                            uvi[i, 1], pos[i, 2], uvi[i, 2]))
            else:
                out_lines.append("f %d/%d/%d %d/%d/%d %d/%d/%d\n" % (
                    pos[i, 0], uvi[i, 0], nrm[i, 0], pos[i, 1], uvi[i, 1], nrm[i, 1],
                    pos[i, 2], uvi[i, 2], nrm[i, 2]))
        fh.write("".join(out_lines))
    # Chart id per face, for checks (tests, --check): one integer a line.
    np.savetxt(out.with_suffix(".charts.txt"), res.chart_of_face, fmt="%d")


# --------------------------------------------------------------------- main


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("input", type=Path, help="mesh to unwrap (.obj, .ply, .gltf, .glb)")
    ap.add_argument("output", type=Path, help="output .obj (an .mtl and .charts.txt go beside it)")
    ap.add_argument("--resolution", type=int, default=1024, help="atlas size in texels (default 1024)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--padding-mm", type=float, default=None,
                   help=f"gap between charts in mm (default {DEFAULT_PADDING_MM:.2f}: 3 sigma of the "
                        "widest skin Gaussian, variance 7.41 mm^2)")
    g.add_argument("--padding-texels", type=int, default=None, help="gap between charts in texels")
    ap.add_argument("--scale", type=float, default=1.0, help="mm per mesh unit (default 1)")
    ap.add_argument("--no-check", action="store_true", help="skip the rasterised overlap/padding check")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)

    def fail(msg: str) -> int:
        print(f"unwrap: error: {args.input}: {msg}", file=sys.stderr)
        return 2

    if args.resolution < 16:
        return fail("--resolution must be at least 16")
    if not (args.scale > 0 and math.isfinite(args.scale)):
        return fail("--scale must be a positive number")
    if args.padding_mm is not None and not args.padding_mm > 0:
        return fail("--padding-mm must be positive")
    if args.padding_texels is not None and args.padding_texels < 1:
        return fail("--padding-texels must be at least 1")
    if args.output.suffix.lower() != ".obj":
        return fail(f"output {args.output} must end in .obj")

    t0 = time.monotonic()
    try:
        mesh = read_mesh(args.input)
        show = not args.quiet and len(mesh.faces) >= PROGRESS_MIN_FACES
        progress = Progress(enabled=show)
        try:
            res = unwrap(mesh, args.resolution, args.scale, args.padding_mm, args.padding_texels,
                         progress)
            checked = ""
            if not args.no_check:
                progress.stage("checking overlap and padding")
                from uvraster import min_chart_gap, rasterise_charts

                labels, overlap = rasterise_charts(res.uv, res.faces, res.chart_of_face,
                                                   res.resolution)
                gap = min_chart_gap(labels, res.padding_texels + 2)
                if overlap.any():
                    raise UnwrapError(f"result has {int(overlap.sum())} texels where charts overlap")
                if gap < res.padding_texels:
                    raise UnwrapError(f"result keeps only {gap:.1f} texels between charts, "
                                      f"{res.padding_texels} asked")
                checked = f"; checked: no overlap, min gap {gap:.1f} texels (conservative)"
            progress.step()
        finally:
            progress.close()
        note = (f"xatlas {res.charts} charts, {res.resolution}x{res.resolution}, padding "
                f"{res.padding_texels} texels, scale {args.scale} mm/unit")
        args.output.parent.mkdir(parents=True, exist_ok=True)
        write_obj(mesh, res, args.input, args.output, note)
    except UnwrapError as exc:
        return fail(str(exc))
    except MemoryError:
        return fail("out of memory")
    pad_mm = res.padding_texels * res.texel_mm_mean
    print(f"{args.input} -> {args.output}: {len(mesh.faces)} triangles, {res.charts} charts, "
          f"utilisation {res.utilisation * 100:.1f}% of {res.resolution}x{res.resolution}, "
          f"padding {res.padding_texels} texels (~{pad_mm:.2f} mm), "
          f"stretch mean {res.texel_mm_mean:.4f} mm/texel, max {res.texel_mm_max:.4f} mm/texel"
          f"{checked}; {time.monotonic() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    sys.exit(main())
