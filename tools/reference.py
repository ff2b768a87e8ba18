#!/usr/bin/env python3
"""Render a path-traced reference of a Mitsuba 3 scene (as written by Lucent's exporter) on the CPU.

    .venv/bin/python tools/reference.py SCENE.xml -o ref.exr --spp N [--seeds 2]
        [--channels auto|separate|rgb] [--integrator auto|volpath|lucent]
        [--width W --height H] [--chunk-spp C] [--variant auto|llvm_ad_rgb|scalar_rgb] [--quiet]
        [--no-reentry]

Writes ``ref.exr`` (linear RGB + alpha = the film's coverage, the mean over the seeds) and, with
two or more seeds, ``ref.noise.exr`` beside it: per pixel and channel the standard error of that
mean, ``std(seed images, ddof=1) / sqrt(seeds)``. It prints the mean relative noise (standard
error / value) over covered pixels (alpha > 0). A progress bar (per channel, seed and chunk of
samples) is drawn when stdout is a terminal. Units are the scene's (Lucent: mm, W/sr, W/mm^2).

Variant: ``llvm_ad_rgb`` when Dr.Jit finds libLLVM (Debian: ``libllvm19``; point
``DRJIT_LIBLLVM_PATH`` at ``libLLVM-19.so`` if it is not found), else ``scalar_rgb`` (C++ volpath
still works there, 4-8x slower; the ``lucent`` integrator needs the LLVM variant).

Channels (``--channels``, default ``auto``: ``separate`` when any homogeneous medium is chromatic)
---------------------------------------------------------------------------------------------
Mitsuba's RGB mode samples free paths with one channel and weights the others per collision; for
media with hundreds of collisions that estimator is heavy-tailed and came out 2-5 % low
(shared/design/REFERENCE.md). ``separate`` renders the scene three times; in render k every
homogeneous medium is grey with channel k's coefficients (``sigma_t = 1 1 1``,
``scale = S * sigma_t[k]``, ``albedo = a_k a_k a_k``) and only channel k of it is kept.

Integrator (``--integrator``, default ``auto``)
-----------------------------------------------
``volpath``: Mitsuba's, with the XML integrator's ``max_depth``/``rr_depth``/``hide_emitters``.
``lucent`` (tools/lucent_volpath.py): volpath plus a second, MIS-combined strategy for delta
lights (point, spot, directional) seen from inside a medium through a ``roughdielectric``
boundary: at each medium scattering vertex it samples the boundary's transmission lobe at a proxy
point towards the light and connects through the real boundary point along that direction. The
choice, against the options in REFERENCE.md: area-light substitutes change the scene (not a
reference of *it*), a downsampled comparison only states the noise instead of removing it, and
re-implementing volpath in C++ is not possible from PyPI wheels. A Python integrator recorded by
Dr.Jit into one LLVM kernel stays unbiased (it only adds a sampling strategy; both share balance
heuristic weights) and is fast enough. Measured on the 2-core machine (marble slab, GGX alpha
0.05, 16x16 pixels, 2 x 512 spp, roulette off, max_depth 4096): per-sample relative standard
deviation 24 with volpath and 0.91 with lucent (variance ~700x lower at the same spp) for 2.5x
the CPU time per sample, so ~280x less time for the same noise. Details in tools/README.md. ``auto`` picks ``lucent`` when the scene has a delta light *and* a shape with an
interior medium behind a ``roughdielectric``; otherwise it keeps the XML's integrator.

``--no-reentry`` (``lucent`` only): paths end where they meet a surface again after leaving
one, so the image holds no interreflection and no light that crosses the air between two parts
(tools/lucent_volpath.py). Not a reference of the scene: against a full reference, it measures
the share of the light that no technique in Lucent carries.

Errors (missing or malformed file, unknown option, scene Mitsuba rejects, mitsuba missing) are
one line ``reference: error: ...`` with exit status 1.
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

PROG = "reference"
DELTA_EMITTERS = {"point", "spot", "directional", "projector"}
ROUGH_BOUNDARIES = {"roughdielectric"}
SMOOTH_BOUNDARIES = {"dielectric"}
KEPT_INTEGRATOR_PARAMS = {"max_depth", "rr_depth", "hide_emitters"}
CHANNELS = "RGB"
LANES_PER_CHUNK = 1 << 18  # samples per render call when --chunk-spp is not given


class ToolError(Exception):
    """A problem reported as one line and exit status 1."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 1 (argparse would print usage and exit 2)
        raise ToolError(message)


def parse_args(argv):
    ap = _Parser(prog="reference.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", type=Path, help="Mitsuba 3 XML scene")
    ap.add_argument("-o", "--output", type=Path, required=True, help="output .exr (RGBA)")
    ap.add_argument("--spp", type=int, required=True, help="samples per pixel per seed")
    ap.add_argument("--seeds", type=int, default=2, help="independent renders averaged (default 2)")
    ap.add_argument("--channels", choices=["auto", "separate", "rgb"], default="auto")
    ap.add_argument("--integrator", choices=["auto", "volpath", "lucent"], default="auto")
    ap.add_argument("--width", type=int, help="override the film width")
    ap.add_argument("--height", type=int, help="override the film height")
    ap.add_argument("--chunk-spp", type=int, help="samples per pixel per render call "
                    f"(default: about {LANES_PER_CHUNK} samples per call)")
    ap.add_argument("--variant", choices=["auto", "llvm_ad_rgb", "scalar_rgb"], default="auto")
    ap.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    ap.add_argument("--no-reentry", action="store_true",
                    help="end paths that meet a surface again after leaving one (lucent only)")
    a = ap.parse_args(argv)
    for name in ("spp", "seeds", "width", "height", "chunk_spp"):
        v = getattr(a, name)
        if v is not None and v < 1:
            raise ToolError(f"--{name.replace('_', '-')} must be >= 1, got {v}")
    if a.output.suffix.lower() != ".exr":
        raise ToolError(f"{a.output}: the output must be an .exr file")
    return a


# ------------------------------------------------------------------------------ XML
def read_scene(path: Path) -> ET.Element:
    if not path.is_file():
        raise ToolError(f"{path}: no such file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise ToolError(f"{path}: malformed XML: {e}") from None
    except OSError as e:
        raise ToolError(f"{path}: cannot read: {e.strerror}") from None
    if root.tag != "scene":
        raise ToolError(f"{path}: the root element is <{root.tag}>, not <scene>")
    return root


def _param(el: ET.Element, name: str):
    for c in el:
        if c.get("name") == name:
            return c
    return None


def _triple(path: Path, mid: str, el: ET.Element | None, default: float):
    """An RGB/float/spectrum parameter as three floats."""
    if el is None:
        return [default] * 3
    v = el.get("value")
    if el.tag not in ("rgb", "float", "spectrum") or v is None:
        raise ToolError(f"{path}: medium '{mid}': {el.get('name')} must be an <rgb> or <float> "
                        f"value to split channels (got <{el.tag}>)")
    try:
        xs = [float(x) for x in v.replace(",", " ").split()]
    except ValueError:
        raise ToolError(f"{path}: medium '{mid}': cannot read {el.get('name')} value "
                        f"'{v}'") from None
    if len(xs) == 1:
        xs = xs * 3
    if len(xs) != 3 or el.tag != "rgb" and len(set(xs)) != 1:
        raise ToolError(f"{path}: medium '{mid}': {el.get('name')} value '{v}' is not 1 or 3 "
                        "numbers")
    return xs


class Medium:
    def __init__(self, path: Path, el: ET.Element):
        self.el = el
        self.id = el.get("id") or el.get("name") or "?"
        self.sigma_t = _triple(path, self.id, _param(el, "sigma_t"), 1.0)
        self.scale = _triple(path, self.id, _param(el, "scale"), 1.0)[0]
        self.albedo = _triple(path, self.id, _param(el, "albedo"), 0.75)

    @property
    def chromatic(self) -> bool:
        def differ(xs):
            return max(xs) - min(xs) > 1e-6 * max(abs(x) for x in xs) if any(xs) else False
        return differ(self.sigma_t) or differ(self.albedo)

    def make_grey(self, el: ET.Element, k: int):
        """Rewrite the (copied) element `el` as the grey medium of channel k."""
        for name in ("sigma_t", "scale", "albedo"):
            c = _param(el, name)
            if c is not None:
                el.remove(c)
        st = self.scale * self.sigma_t[k]
        a = self.albedo[k]
        for i, (tag, name, value) in enumerate([("rgb", "sigma_t", "1 1 1"),
                                                ("float", "scale", f"{st:.9g}"),
                                                ("rgb", "albedo", f"{a:.9g} {a:.9g} {a:.9g}")]):
            el.insert(i, ET.Element(tag, {"name": name, "value": value}))


class SceneInfo:
    """What the tool needs to know about a scene, read from its XML."""

    def __init__(self, path: Path, root: ET.Element):
        self.path = path
        self.root = root
        ids = {e.get("id"): e for e in root.iter() if e.get("id") and e.tag != "ref"}
        self.homogeneous = [e for e in root.iter("medium") if e.get("type") == "homogeneous"]
        self.other_media = [e for e in root.iter("medium") if e.get("type") != "homogeneous"]
        self.delta_lights = sorted({e.get("type") for e in root.iter("emitter")
                                    if e.get("type") in DELTA_EMITTERS})
        self.rough_media = self.smooth_media = 0
        for shape in root.iter("shape"):
            interior = None
            bsdf_types: set[str] = set()
            for c in shape:
                target = ids.get(c.get("id")) if c.tag == "ref" else c
                if target is None:
                    continue
                if c.get("name") == "interior" and target.tag == "medium":
                    interior = target
                elif target.tag == "bsdf":
                    bsdf_types |= {b.get("type") for b in target.iter("bsdf")}
            if interior is not None:
                self.rough_media += bool(bsdf_types & ROUGH_BOUNDARIES)
                self.smooth_media += bool(bsdf_types & SMOOTH_BOUNDARIES)
        self._media = None

    @property
    def media(self) -> list[Medium]:
        if self._media is None:
            self._media = [Medium(self.path, e) for e in self.homogeneous]
        return self._media

    def integrator_el(self):
        return self.root.find("integrator")

    def integrator_params(self) -> dict[str, str]:
        el = self.integrator_el()
        out = {}
        if el is not None:
            for c in el:
                if c.get("name") in KEPT_INTEGRATOR_PARAMS:
                    out[c.get("name")] = c.get("value")
        return out


def build_xml(info: SceneInfo, integrator: str | None, channel: int | None,
              width: int | None, height: int | None, reentry: bool = True) -> str:
    """The scene as XML text: integrator replaced (None = keep), media grey for `channel`,
    film RGBA float32 at the requested size; `reentry` False: the lucent integrator's
    parameter of that name."""
    root = copy.deepcopy(info.root)
    originals = list(info.root.iter())
    copies = list(root.iter())
    where = {id(o): c for o, c in zip(originals, copies)}
    if channel is not None:
        for m in info.media:
            m.make_grey(where[id(m.el)], channel)
    if integrator is not None:
        old = root.find("integrator")
        params = info.integrator_params()
        new = ET.Element("integrator", {"type": integrator})
        if old is not None:
            for c in old:
                if c.get("name") in params:
                    new.append(copy.deepcopy(c))
            idx = list(root).index(old)
            root.remove(old)
            root.insert(idx, new)
        else:
            root.insert(0, new)
        if not reentry:
            ET.SubElement(new, "boolean", {"name": "reentry", "value": "false"})
    sensor = root.find("sensor")
    if sensor is None:
        raise ToolError(f"{info.path}: no <sensor> in the scene")
    film = sensor.find("film")
    if film is None:
        film = ET.SubElement(sensor, "film", {"type": "hdrfilm"})
    if film.get("type") != "hdrfilm":
        raise ToolError(f"{info.path}: the film is '{film.get('type')}', only hdrfilm is supported")
    for name, tag, value in (("width", "integer", width), ("height", "integer", height),
                             ("pixel_format", "string", "rgba"),
                             ("component_format", "string", "float32")):
        if value is None:
            continue
        c = _param(film, name)
        if c is None:
            c = ET.SubElement(film, tag, {"name": name})
        c.set("value", str(value))
    return ET.tostring(root, encoding="unicode")


# ------------------------------------------------------------------------- Mitsuba
def import_mitsuba(variant: str):
    """(mi, dr, variant, note) with the variant set."""
    try:
        import drjit as dr
        import mitsuba as mi
    except ImportError as e:
        raise ToolError(f"mitsuba is not installed ({e}); run: .venv/bin/pip install -r "
                        "tools/requirements.txt") from None
    note = ""
    if variant == "auto":
        llvm = "llvm_ad_rgb" in mi.variants() and bool(dr.has_backend(dr.JitBackend.LLVM))
        variant = "llvm_ad_rgb" if llvm else "scalar_rgb"
        if not llvm:
            note = ("libLLVM not found (install libllvm19, set DRJIT_LIBLLVM_PATH): falling back "
                    "to scalar_rgb")
    elif variant == "llvm_ad_rgb" and not dr.has_backend(dr.JitBackend.LLVM):
        raise ToolError("llvm_ad_rgb needs libLLVM: install libllvm19 and set DRJIT_LIBLLVM_PATH="
                        "/usr/lib/x86_64-linux-gnu/libLLVM-19.so")
    mi.set_variant(variant)
    return mi, dr, variant, note


def load(mi, path: Path, xml: str):
    try:
        return mi.load_string(xml)
    except Exception as e:  # Mitsuba raises RuntimeError with a multi-line message
        msg = " ".join(str(e).split())
        raise ToolError(f"{path}: Mitsuba cannot load the scene: {msg}") from None


def choose(args, info: SceneInfo, variant: str):
    """(integrator type or None = keep the XML's, why, separate channels?, why)."""
    if args.integrator == "auto":
        if info.delta_lights and info.rough_media:
            integ = "lucent"
            why = (f"auto: {'/'.join(info.delta_lights)} light(s) and {info.rough_media} medium "
                   "behind a roughdielectric")
            if variant != "llvm_ad_rgb":
                integ, why = "volpath", why + "; lucent needs llvm_ad_rgb, using volpath (noisy)"
        else:
            el = info.integrator_el()
            integ, why = None, "auto: as in the XML (no delta light behind a rough boundary)"
            why = f"{el.get('type') if el is not None else 'path (Mitsuba default)'}; {why}"
    else:
        integ, why = args.integrator, "requested"
        if integ == "lucent" and variant != "llvm_ad_rgb":
            raise ToolError("--integrator lucent needs the llvm_ad_rgb variant (libLLVM not found:"
                            " install libllvm19 and set DRJIT_LIBLLVM_PATH)")
    if args.no_reentry and integ != "lucent":
        raise ToolError(f"--no-reentry needs the lucent integrator, not {integ or 'the XML one'}"
                        f" ({why})")
    if args.channels == "auto":
        chrom = [m.id for m in info.media if m.chromatic]
        separate = bool(chrom)
        cwhy = (f"auto: chromatic media {', '.join(chrom)}" if chrom
                else "auto: no chromatic homogeneous medium")
    else:
        separate = args.channels == "separate"
        cwhy = "requested"
    if separate:
        _ = info.media  # parse errors surface here
    return integ, why, separate, cwhy


def render(args, mi, info: SceneInfo, integ, separate: bool, say):
    from tqdm import tqdm

    tools_dir = Path(__file__).resolve().parent
    if integ == "lucent":
        sys.path.insert(0, str(tools_dir))
        import lucent_volpath  # noqa: F401  (registers the plugin)

    mi.file_resolver().prepend(str(info.path.resolve().parent))
    reentry = not args.no_reentry
    jobs = [(k, build_xml(info, integ, k, args.width, args.height, reentry)) for k in range(3)] \
        if separate else [(None, build_xml(info, integ, None, args.width, args.height, reentry))]
    progress = tqdm(total=len(jobs) * args.seeds * args.spp, unit="spp", leave=False,
                    disable=args.quiet or not sys.stdout.isatty(), dynamic_ncols=True)
    per_seed = None
    try:
        for j, (k, xml) in enumerate(jobs):
            scene = load(mi, info.path, xml)
            sensor = scene.sensors()[0]
            w, h = (int(x) for x in sensor.film().crop_size())
            chunk = args.chunk_spp or max(1, min(args.spp, LANES_PER_CHUNK // (w * h)))
            if per_seed is None:
                per_seed = np.zeros((args.seeds, h, w, 4))
            for s in range(args.seeds):
                acc = np.zeros((h, w, 4))
                for c, first in enumerate(range(0, args.spp, chunk)):
                    n = min(chunk, args.spp - first)
                    progress.set_description(
                        (f"{CHANNELS[k]} " if k is not None else "") + f"seed {s + 1}/{args.seeds}")
                    seed = ((s * len(jobs) + j) << 16) + c
                    img = np.array(mi.render(scene, spp=n, seed=seed), dtype=np.float64)
                    if img.ndim != 3 or img.shape[2] != 4:
                        raise ToolError(f"{info.path}: the film gave {img.shape}, expected RGBA")
                    acc += img * n
                    progress.update(n)
                acc /= args.spp
                if k is None:
                    per_seed[s] = acc
                else:
                    per_seed[s, :, :, k] = acc[:, :, k]
                    per_seed[s, :, :, 3] += acc[:, :, 3] / len(jobs)
            del scene
    finally:
        progress.close()
    return per_seed


def write_exr(mi, path: Path, arr: np.ndarray):
    fmt = mi.Bitmap.PixelFormat.RGBA if arr.shape[2] == 4 else mi.Bitmap.PixelFormat.RGB
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        mi.Bitmap(np.ascontiguousarray(arr, dtype=np.float32), fmt).write(str(path))
    except Exception as e:
        raise ToolError(f"{path}: cannot write: {' '.join(str(e).split())}") from None


def noise_path(out: Path) -> Path:
    return out.with_name(out.name[: -len(out.suffix)] + ".noise.exr")


def main(argv=None) -> int:
    try:
        args = parse_args(argv)
        say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, flush=True))
        root = read_scene(args.scene)
        info = SceneInfo(args.scene, root)
        mi, dr, variant, note = import_mitsuba(args.variant)
        integ, why, separate, cwhy = choose(args, info, variant)
        if note:
            say(f"{PROG}: {note}")
        params = info.integrator_params()
        say(f"{PROG}: variant {variant}; integrator {integ or 'as in the XML'} ({why}); "
            f"max_depth {params.get('max_depth', 'default')}, rr_depth "
            f"{params.get('rr_depth', 'default')}; channels {'separate' if separate else 'rgb'} "
            f"({cwhy})")
        if info.delta_lights and info.smooth_media:
            say(f"{PROG}: warning: {info.smooth_media} medium behind a smooth dielectric: delta "
                "lights cannot reach it (use roughdielectric)")
        rf = info.root.find("sensor/film/rfilter")
        if rf is None or rf.get("type") != "box":
            say(f"{PROG}: warning: the film's rfilter is "
                f"{rf.get('type') if rf is not None else 'not set (Mitsuba: gaussian)'}, not box")
        if info.other_media and separate:
            say(f"{PROG}: warning: non-homogeneous media are rendered unchanged in each channel")
        t0 = time.time()
        per_seed = render(args, mi, info, integ, separate, say)
        mean = per_seed.mean(axis=0)
        write_exr(mi, args.output, mean)
        h, w = mean.shape[:2]
        say(f"{PROG}: {w}x{h}, {args.seeds} seed(s) x {args.spp} spp"
            f"{' x 3 channels' if separate else ''} in {time.time() - t0:.1f} s; wrote {args.output}")
        if args.seeds >= 2:
            se = per_seed[..., :3].std(axis=0, ddof=1) / math.sqrt(args.seeds)
            write_exr(mi, noise_path(args.output), se)
            covered = mean[..., 3] > 0
            val = mean[..., :3]
            ok = covered[..., None] & (val > 0)
            rel = np.where(ok, se / np.where(ok, val, 1.0), np.nan)
            per_ch = [np.nanmean(rel[..., c]) if ok[..., c].any() else float("nan")
                      for c in range(3)]
            overall = np.nanmean(rel) if ok.any() else float("nan")
            say(f"{PROG}: mean relative noise over {int(covered.sum())} covered pixels: "
                f"{100 * overall:.3g} % (R {100 * per_ch[0]:.3g} %, G {100 * per_ch[1]:.3g} %, "
                f"B {100 * per_ch[2]:.3g} %); wrote {noise_path(args.output)}")
        else:
            say(f"{PROG}: one seed: no noise estimate written")
        return 0
    except ToolError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
