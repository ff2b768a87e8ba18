"""tools/reference.py: units and light models on a Lambertian plane, subsurface transport in thick
marble and skin slabs against an independent random walk, the channel split, and one-line errors.

Every render goes through the command line, as a user runs it. The slab tests ask for
``--integrator lucent``, which needs the llvm_ad_rgb variant (libLLVM): without it they fail with
the tool's one-line error instead of taking hours with volpath.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from conftest import TOOLS

import mitsuba as mi  # CI installs it (tools/requirements.txt); the tests read EXRs with it

mi.set_variant("scalar_rgb")

REFERENCE = TOOLS / "reference.py"


def run_tool(*args, cwd=None, env=None, timeout=300):
    return subprocess.run([sys.executable, str(REFERENCE), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd, env=env)


def render(scene: Path, out: Path, *args, cwd=None):
    proc = run_tool(scene, "-o", out, *args, cwd=cwd)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    img = np.array(mi.Bitmap(str(out)), dtype=np.float64)
    noise_file = out.with_name(out.stem + ".noise.exr")
    noise = np.array(mi.Bitmap(str(noise_file)), dtype=np.float64) if noise_file.exists() else None
    return img, noise, proc.stdout


# ----------------------------------------------------------------------------- Lambertian plane
ALBEDO = 0.5
RES = 16
FOV_DEG = 40.0
CAM_H = 100.0  # mm, camera on the +z axis looking down at the plane z = 0 (up = +y)
SPP = 256


def plane_scene(folder: Path, emitter: str) -> Path:
    """A 1000 mm square diffuse plane as an OBJ in a subfolder (relative path in the XML)."""
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    (folder / "meshes" / "plane.obj").write_text(
        "v -500 -500 0\nv 500 -500 0\nv 500 500 0\nv -500 500 0\nvn 0 0 1\n"
        "f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n")
    xml = f"""<scene version="3.0.0">
  <integrator type="volpath"><integer name="max_depth" value="8"/><integer name="rr_depth" value="5"/></integrator>
  <sensor type="perspective">
    <float name="fov" value="{FOV_DEG}"/><string name="fov_axis" value="y"/>
    <transform name="to_world"><lookat origin="0 0 {CAM_H}" target="0 0 0" up="0 1 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/>
      <rfilter type="box"/></film>
  </sensor>
  <shape type="obj"><string name="filename" value="meshes/plane.obj"/>
    <bsdf type="diffuse"><rgb name="reflectance" value="{ALBEDO}"/></bsdf></shape>
  {emitter}
</scene>"""
    path = folder / "plane.xml"
    path.write_text(xml)
    return path


def plane_points(sub: int = 8):
    """World points on z = 0 seen through a sub x sub grid inside each pixel: (RES, RES, sub^2, 3).

    Mitsuba's look_at makes camera +x = cross(up, dir) = world -x here, camera +y = world +y;
    film u grows to the right (camera -x) and v downwards (camera -y)."""
    t = math.tan(math.radians(FOV_DEG) / 2)
    f = (np.arange(sub) + 0.5) / sub
    u = (np.arange(RES)[:, None] + f[None, :]).ravel() / RES  # (RES*sub,) left to right
    v = u.copy()  # square image
    cam_x = (1 - 2 * u) * t  # camera x (world -x) of the direction with camera z = 1
    cam_y = (1 - 2 * v) * t
    X = -cam_x * CAM_H
    Y = cam_y * CAM_H
    pts = np.zeros((RES, sub, RES, sub, 3))
    pts[..., 0] = X.reshape(1, 1, RES, sub)
    pts[..., 1] = Y.reshape(RES, sub, 1, 1)
    return pts.transpose(0, 2, 1, 3, 4).reshape(RES, RES, sub * sub, 3)


def check_plane(img, noise, expected_rgb):
    """Pixel-wise comparison. The expected value is the box-filter average of the analytic radiance
    over each pixel (8 x 8 points per pixel, so the box filter itself adds < 0.01 %). What is left
    is Monte Carlo noise from where the SPP samples fall inside a pixel: the radiance varies by up
    to ~10 % across a pixel here, i.e. a per-sample relative std of ~3 %, ~0.2 % per pixel at 256
    spp and ~0.15 % for the mean of 2 seeds. Tolerances: 1 % per pixel (> 5 sigma), 0.1 % for the
    mean over the image (~10 sigma of its ~0.01 %), and the noise file must predict the actual
    squared error: sum (ref - expected)^2 / sum noise^2 lies in [0.5, 2] (it is F(256, 256)-
    distributed around 1; 99 % of it lies in [0.72, 1.38])."""
    assert img.shape == (RES, RES, 4)
    np.testing.assert_allclose(img[..., 3], 1.0, atol=1e-6)  # the plane covers every pixel
    for c in range(3):
        rel = img[..., c] / expected_rgb[..., c] - 1
        assert np.abs(rel).max() < 0.01, (c, np.abs(rel).max())
        assert abs(img[..., c].mean() / expected_rgb[..., c].mean() - 1) < 1e-3
        ratio = ((img[..., c] - expected_rgb[..., c]) ** 2).sum() / (noise[..., c] ** 2).sum()
        assert 0.5 < ratio < 2.0, (c, ratio)


def run_plane(tmp_path, emitter):
    scene = plane_scene(tmp_path / "scene", emitter)
    # run from another folder: the OBJ path must resolve against the XML's folder
    (tmp_path / "elsewhere").mkdir()
    img, noise, out = render(scene, tmp_path / "ref.exr", "--spp", SPP, "--width", RES,
                             "--height", RES, cwd=tmp_path / "elsewhere")
    assert "integrator as in the XML (volpath" in out
    return img, noise


def point_radiance(pts, light, intensity):
    d = light[None, None, None, :] - pts
    r2 = (d**2).sum(-1)
    cos = d[..., 2] / np.sqrt(r2)
    return ALBEDO / math.pi * intensity * cos / r2


def test_point_light_matches_inverse_square_law(tmp_path):
    light = np.array([20.0, 10.0, 60.0])
    intensity = np.array([1000.0, 500.0, 250.0])  # W/sr
    img, noise = run_plane(tmp_path, f'<emitter type="point"><point name="position" x="{light[0]}" '
                           f'y="{light[1]}" z="{light[2]}"/><rgb name="intensity" '
                           f'value="{" ".join(map(str, intensity))}"/></emitter>')
    pts = plane_points()
    expected = np.stack([point_radiance(pts, light, i).mean(-1) for i in intensity], -1)
    check_plane(img, noise, expected)


def test_spot_light_inside_full_cone_matches_point_light(tmp_path):
    light = np.array([-15.0, 20.0, 70.0])
    beam_deg, cutoff_deg = 65.0, 80.0  # Mitsuba ramps linearly from beam_width to cutoff_angle
    pts = plane_points()
    axis = -light / np.linalg.norm(light)  # aimed at the origin
    to_pts = pts - light
    ang = np.degrees(np.arccos((to_pts @ axis) / np.linalg.norm(to_pts, axis=-1)))
    assert ang.max() < beam_deg - 5, ang.max()  # every visible point is in the full-intensity cone
    intensity = 800.0
    img, noise = run_plane(
        tmp_path, f'<emitter type="spot"><transform name="to_world"><lookat origin="{light[0]} '
        f'{light[1]} {light[2]}" target="0 0 0" up="0 1 0"/></transform><rgb name="intensity" '
        f'value="{intensity}"/><float name="cutoff_angle" value="{cutoff_deg}"/><float '
        f'name="beam_width" value="{beam_deg}"/></emitter>')
    e = point_radiance(pts, light, intensity).mean(-1)
    check_plane(img, noise, np.stack([e, e, e], -1))


def test_directional_light_irradiance(tmp_path):
    d = np.array([0.3, -0.4, -1.0])  # propagation direction
    irradiance = 0.02  # W/mm^2 on a plane perpendicular to d
    cos = -d[2] / np.linalg.norm(d)
    img, noise = run_plane(tmp_path, f'<emitter type="directional"><vector name="direction" '
                           f'x="{d[0]}" y="{d[1]}" z="{d[2]}"/><rgb name="irradiance" '
                           f'value="{irradiance}"/></emitter>')
    expected = np.full((RES, RES, 3), ALBEDO / math.pi * irradiance * cos)
    # Constant radiance: no jitter noise at all, so only the value is checked (float32 EXR).
    np.testing.assert_allclose(img[..., :3], expected, rtol=1e-4)
    np.testing.assert_allclose(img[..., 3], 1.0, atol=1e-6)
    assert np.abs(noise[..., :3]).max() <= 1e-5 * expected.max()



def test_no_reentry_ends_paths_at_a_second_surface(tmp_path):
    """``--no-reentry`` (the lucent integrator's ``reentry = false``) keeps the light that leaves
    a surface once and drops the rest. The floor of the plane scene gets a wall beside it, both
    lit by a directional light at 45 degrees (the wall at x = -40 mm faces +x, out of the
    camera's view, and shadows nothing the camera sees). With re-entry the floor also gets the
    light reflected off the wall: for a floor point s mm from a 100 mm wall of length 200 the
    wall's form factor is about 0.5 (1 - s / sqrt(s^2 + 100^2)), 0.17-0.48 over the image, so
    albedo x that is 8-24 % more than the direct light, 15 % on average (per pixel the estimate's
    noise is about 2 % of the direct light at 2 x 64 spp). Without re-entry every path that
    leaves the floor and meets the wall ends, and what is left is the direct light alone, which
    next-event estimation gives exactly (constant radiance: no sampling noise, float32 EXR)."""
    d = np.array([-1.0, 0.0, -1.0])  # propagation direction
    irradiance = 0.02
    cos = -d[2] / np.linalg.norm(d)
    scene = plane_scene(tmp_path / "scene", f'<emitter type="directional"><vector name="direction" '
                        f'x="{d[0]}" y="{d[1]}" z="{d[2]}"/><rgb name="irradiance" '
                        f'value="{irradiance}"/></emitter>')
    text = scene.read_text().replace("</scene>", """  <shape type="obj"><string name="filename" value="meshes/wall.obj"/>
    <bsdf type="diffuse"><rgb name="reflectance" value="%s"/></bsdf></shape>
</scene>""" % ALBEDO)
    scene.write_text(text)
    (scene.parent / "meshes" / "wall.obj").write_text(
        "v -40 -100 0\nv -40 100 0\nv -40 100 100\nv -40 -100 100\nvn 1 0 0\n"
        "f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n")
    direct = ALBEDO / math.pi * irradiance * cos
    common = ("--spp", 64, "--width", RES, "--height", RES, "--integrator", "lucent")
    once, _, _ = render(scene, tmp_path / "once.exr", *common, "--no-reentry")
    np.testing.assert_allclose(once[..., :3], direct, rtol=1e-4)
    full, _, _ = render(scene, tmp_path / "full.exr", *common)
    gain = full[..., :3].mean() / direct
    assert 1.08 < gain < 1.25, gain
    # Nearer the wall (left of the image: camera +x is world -x), more of its light.
    assert full[:, : RES // 4, :3].mean() > full[:, -RES // 4:, :3].mean()
    # Only the lucent integrator has the option: one line, exit status 1.
    proc = run_tool(scene, "-o", tmp_path / "x.exr", "--spp", 1, "--integrator", "volpath",
                    "--no-reentry")
    assert proc.returncode == 1 and "--no-reentry needs the lucent integrator" in proc.stderr, proc.stderr

# ------------------------------------------------------------------ semi-infinite slabs (Jensen)
# Expected exit radiance per unit irradiance at 30 degrees from the normal, light at normal
# incidence, smooth Fresnel boundary (eta 1.5), isotropic scattering with the reduced coefficients.
# Computed once by tools/tests/semi_infinite_walk.py (analog random walk in numpy, independent of
# Mitsuba; collision estimator for the radiance), standard errors over 20 batches:
#   --material marble --photons 2000000 --seed 1   (2,000,000 photons per channel)
#   --material skin1  --photons 4000000 --seed 2   (4,000,000 photons per channel)
# R_d is the single + multiple scattering diffuse reflectance (specular reflection excluded).
WALK = {
    #          R_d (R, G, B)               L(30 deg) / E (R, G, B)      std. error of L
    "marble": ((0.80429, 0.76730, 0.73094), (0.26965, 0.25746, 0.24505), (0.00019, 0.00020, 0.00016)),
    "skin1": ((0.34970, 0.15721, 0.08189), (0.11596, 0.05164, 0.02686), (0.00006, 0.00003, 0.00001)),
}
JENSEN = {  # sigma_s', sigma_a in mm^-1 (ALGORITHMS.md section 1)
    "marble": ((2.19, 2.62, 3.00), (0.0021, 0.0041, 0.0071)),
    "skin1": ((0.74, 0.88, 1.01), (0.032, 0.17, 0.48)),
}
ETA = 1.5
GGX_ALPHA = 0.01
EXIT_DEG = 30.0
E_SLAB = 2.0  # W/mm^2


def test_walk_values_match_the_exit_factor_in_reference_md():
    # REFERENCE.md: marble's exit radiance is 1.04-1.05 x R_d / pi near the normal. The walk gives
    # 1.053 at 0 degrees and at 30 degrees (the factor is flat there); skin is a little lower.
    rd, lo, _ = WALK["marble"]
    for c in range(3):
        assert 1.04 <= math.pi * lo[c] / rd[c] <= 1.06
    rd, lo, _ = WALK["skin1"]
    for c in range(3):
        assert 1.0 <= math.pi * lo[c] / rd[c] <= 1.06


def slab_scene(folder: Path, material: str, channels: str, max_depth: int) -> Path:
    """A 200 x 200 x 200 mm block (top face z = 0), roughdielectric GGX alpha 0.01, under a
    directional light along -z, seen by an orthographic camera 30 degrees off the normal (a 4 mm
    wide patch). All pixels see the same exit direction over a laterally uniform slab."""
    ss, sa = JENSEN[material]
    st = [s + a for s, a in zip(ss, sa)]
    if channels == "red":  # grey medium with the red coefficients
        st_rgb, scale, albedo = [1.0] * 3, st[0], [ss[0] / st[0]] * 3
    else:  # the exporter's form: sigma_t divided by its maximum, scale = that maximum
        scale = max(st)
        st_rgb, albedo = [s / scale for s in st], [s / t for s, t in zip(ss, st)]
    th = math.radians(EXIT_DEG)
    xml = f"""<scene version="3.0.0">
  <integrator type="volpath"><integer name="max_depth" value="{max_depth}"/>
    <integer name="rr_depth" value="{max_depth + 1}"/></integrator>
  <sensor type="orthographic">
    <transform name="to_world"><scale x="2" y="2"/>
      <lookat origin="{100 * math.sin(th)} 0 {100 * math.cos(th)}" target="0 0 0" up="0 0 1"/></transform>
    <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/>
      <rfilter type="box"/></film>
  </sensor>
  <medium type="homogeneous" id="{material}">
    <rgb name="sigma_t" value="{' '.join(f'{v:.9g}' for v in st_rgb)}"/>
    <float name="scale" value="{scale:.9g}"/>
    <rgb name="albedo" value="{' '.join(f'{v:.9g}' for v in albedo)}"/>
    <phase type="isotropic"/>
  </medium>
  <bsdf type="roughdielectric" id="boundary"><string name="distribution" value="ggx"/>
    <float name="alpha" value="{GGX_ALPHA}"/><float name="int_ior" value="{ETA}"/>
    <float name="ext_ior" value="1"/></bsdf>
  <shape type="cube">
    <transform name="to_world"><scale value="100"/><translate z="-100"/></transform>
    <ref id="boundary"/><ref name="interior" id="{material}"/>
  </shape>
  <emitter type="directional"><vector name="direction" x="0" y="0" z="-1"/>
    <rgb name="irradiance" value="{E_SLAB}"/></emitter>
</scene>"""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{material}.xml"
    path.write_text(xml)
    return path


def specular_tail() -> float:
    """Radiance / E of the GGX reflection of the light towards the camera (Mitsuba's
    roughdielectric: F D G / (4 cos_o)); about 8e-5, added to the expected value."""
    from semi_infinite_walk import fresnel

    th_h = math.radians(EXIT_DEG / 2)
    a2 = GGX_ALPHA**2
    d = 1 / (math.pi * a2 * math.cos(th_h) ** 4 * (1 + math.tan(th_h) ** 2 / a2) ** 2)
    g1 = 2 / (1 + math.sqrt(1 + a2 * math.tan(math.radians(EXIT_DEG)) ** 2))
    f = float(fresnel(np.array([math.cos(th_h)]), 1 / ETA)[0])
    return f * d * g1 / (4 * math.cos(math.radians(EXIT_DEG)))


def check_slab(img, noise, material, channels):
    """Tolerance: |mean / expected - 1| <= 1 % + 4 standard errors of the mean + the walk's own
    standard error (<= 0.07 %). The 1 % covers the energy the single-scattering GGX boundary loses
    (REFERENCE.md: -1.9 % of R_d at alpha 0.05 for marble; at alpha 0.01 and 30 degrees these
    renders come out 0.4-0.5 % low in every channel), roulette-free depth truncation (marble at
    4096 bounces < 0.01 %, skin at 1024 nothing measurable) and the finite 200 mm block (diffusion
    lengths are under 10 mm). The standard error of the image mean comes from the noise file
    (pixels are independent; ~0.5-0.7 % here, so the bound is about 3.5 %) and must itself be under
    1.5 %, or the test would not test anything. It catches wrong units, lost factors (1/pi, eta^2,
    Fresnel), wrong MIS weights or channel assembly, not a 1-2 % bias."""
    assert np.all(img[..., 3] > 0.999)
    _, lo, lo_se = WALK[material]
    spec = specular_tail()
    for c in range(3):
        k = 0 if channels == "red" else c
        expected = E_SLAB * (lo[k] + spec)
        mean = img[..., c].mean()
        se = math.sqrt((noise[..., c] ** 2).sum()) / noise[..., c].size
        assert se / mean < 0.015, (material, c, se / mean)
        tol = 0.01 + 4 * se / mean + lo_se[k] / lo[k]
        assert abs(mean / expected - 1) <= tol, (material, "RGB"[c], mean, expected, tol)


def test_no_reentry_leaves_a_convex_block_as_it_is(tmp_path):
    """Light that leaves a convex body never meets it again, so ``--no-reentry`` must not change
    a lit block of skin at all: the cut has to leave every path inside the medium, its internal
    reflections and its exits alone (one that also counted the entry into the medium as leaving
    took 20-65 % of each pixel away). Both renders draw the same samples (the cut takes no
    random numbers), so they agree to float precision."""
    scene = slab_scene(tmp_path, "skin1", "red", 256)
    args = ("--spp", 16, "--seeds", 1, "--integrator", "lucent")
    full, _, _ = render(scene, tmp_path / "full.exr", *args)
    once, _, _ = render(scene, tmp_path / "once.exr", *args, "--no-reentry")
    assert full[..., :3].min() > 0
    np.testing.assert_allclose(once[..., :3], full[..., :3], rtol=1e-5)


def test_no_reentry_keeps_the_light_of_an_area_emitter(tmp_path):
    """Under an area light, BSDF sampling reaches the light by meeting its surface after leaving
    the floor, and MIS gives those paths their share of the direct light. ``--no-reentry`` must
    not cut them: with the floor alone under a square light (out of the camera's view), nothing
    else can be cut, so both renders draw the same samples and agree to float precision. Cutting
    at the emitter too took up to 8.5 % of a pixel away (a third of them off by over 1e-5)."""
    light = ('<shape type="rectangle"><transform name="to_world"><scale value="20"/>'
             '<rotate x="1" angle="180"/><translate x="70" z="40"/></transform>'
             '<emitter type="area"><rgb name="radiance" value="0.05"/></emitter></shape>')
    scene = plane_scene(tmp_path / "scene", light)
    args = ("--spp", 16, "--seeds", 1, "--width", RES, "--height", RES, "--integrator", "lucent")
    full, _, _ = render(scene, tmp_path / "full.exr", *args)
    once, _, _ = render(scene, tmp_path / "once.exr", *args, "--no-reentry")
    assert full[..., :3].min() > 0
    np.testing.assert_allclose(once[..., :3], full[..., :3], rtol=1e-5)


def test_marble_slab_red_channel_matches_random_walk(tmp_path):
    # Marble's albedo is 0.999: thousands of bounces, so roulette is off (rr_depth > max_depth)
    # and max_depth is 4096 (REFERENCE.md). Red only (grey medium) keeps the test to ~16k paths.
    scene = slab_scene(tmp_path, "marble", "red", 4096)
    img, noise, out = render(scene, tmp_path / "marble.exr", "--spp", 128, "--seeds", 2,
                             "--integrator", "lucent")
    assert "channels rgb" in out
    check_slab(img, noise, "marble", "red")


def test_skin_slab_separate_channels_match_random_walk(tmp_path):
    # Chromatic skin: --channels auto must split the channels; --integrator auto must pick lucent
    # (directional light, medium behind a roughdielectric).
    scene = slab_scene(tmp_path, "skin1", "rgb", 1024)
    img, noise, out = render(scene, tmp_path / "skin.exr", "--spp", 128, "--seeds", 2)
    assert "integrator lucent (auto" in out and "channels separate (auto" in out, out
    check_slab(img, noise, "skin1", "rgb")


# ------------------------------------------------------------------------- XML and errors
CHROMATIC = """<scene version="3.0.0">
  <integrator type="volpath"><integer name="max_depth" value="64"/><integer name="rr_depth" value="65"/>
    <boolean name="hide_emitters" value="false"/></integrator>
  <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="4"/>
    <integer name="height" value="4"/><string name="pixel_format" value="rgb"/></film></sensor>
  <medium type="homogeneous" id="m">
    <rgb name="sigma_t" value="0.5 1 0.25"/><float name="scale" value="4"/>
    <rgb name="albedo" value="0.9, 0.8, 0.7"/><phase type="isotropic"/></medium>
  <shape type="sphere"><bsdf type="roughdielectric"><float name="alpha" value="0.05"/></bsdf>
    <ref name="interior" id="m"/></shape>
  <emitter type="spot"/>
</scene>"""


def test_channel_split_and_integrator_rewrite(tmp_path):
    import reference

    path = tmp_path / "s.xml"
    path.write_text(CHROMATIC)
    info = reference.SceneInfo(path, reference.read_scene(path))
    assert info.delta_lights == ["spot"] and info.rough_media == 1
    assert [m.chromatic for m in info.media] == [True]
    root = ET.fromstring(reference.build_xml(info, "lucent", 1, 32, 16))
    med = root.find("medium")
    vals = {c.get("name"): c.get("value") for c in med}
    # channel 1 (green): sigma_t = 1 1 1, scale = 4 * 1, albedo = 0.8 on all channels
    assert vals["sigma_t"] == "1 1 1" and float(vals["scale"]) == 4.0
    assert [float(x) for x in vals["albedo"].split()] == [0.8, 0.8, 0.8]
    assert med.find("phase") is not None
    integ = root.find("integrator")
    assert integ.get("type") == "lucent"
    assert {c.get("name"): c.get("value") for c in integ} == {
        "max_depth": "64", "rr_depth": "65", "hide_emitters": "false"}
    film = {c.get("name"): c.get("value") for c in root.find("sensor/film")}
    assert film == {"width": "32", "height": "16", "pixel_format": "rgba",
                    "component_format": "float32"}
    # blue: scale = 4 * 0.25
    root = ET.fromstring(reference.build_xml(info, None, 2, None, None))
    assert float(root.find("medium/float[@name='scale']").get("value")) == 1.0
    assert root.find("integrator").get("type") == "volpath"  # None keeps the XML's integrator


def assert_one_line_error(proc, *fragments):
    assert proc.returncode == 1, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("reference: error: "), lines[0]
    for f in fragments:
        assert f in lines[0], lines[0]
    assert "Traceback" not in proc.stdout + proc.stderr


def test_errors_are_one_line_with_exit_status_1(tmp_path):
    out = tmp_path / "o.exr"
    missing = tmp_path / "missing.xml"
    assert_one_line_error(run_tool(missing, "-o", out, "--spp", 1), str(missing), "no such file")

    bad = tmp_path / "bad.xml"
    bad.write_text('<scene version="3.0.0"><shape type="sphere">\n</scene>')
    assert_one_line_error(run_tool(bad, "-o", out, "--spp", 1), str(bad), "malformed XML")

    good = tmp_path / "good.xml"
    good.write_text(CHROMATIC)
    assert_one_line_error(run_tool(good, "-o", out, "--spp", 1, "--bogus"), "--bogus")
    assert_one_line_error(run_tool(good, "-o", out, "--spp", 0), "--spp")

    rejected = tmp_path / "rejected.xml"
    rejected.write_text(CHROMATIC.replace('type="sphere"', 'type="no_such_plugin"'))
    assert_one_line_error(run_tool(rejected, "-o", out, "--spp", 1), str(rejected),
                          "Mitsuba cannot load")
    assert not out.exists()


def test_missing_mitsuba_is_one_line(tmp_path):
    fake = tmp_path / "fake" / "mitsuba"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError(\"No module named 'mitsuba'\")\n")
    scene = tmp_path / "s.xml"
    scene.write_text(CHROMATIC)
    env = dict(os.environ, PYTHONPATH=str(fake.parent))
    assert_one_line_error(run_tool(scene, "-o", tmp_path / "o.exr", "--spp", 1, env=env),
                          "mitsuba is not installed")


# ----------------------------------------------------------- lucent integrator: MIS consistency
PDF_CHECK = r"""
import sys
import numpy as np
import mitsuba as mi, drjit as dr
mi.set_variant("llvm_ad_rgb")
sys.path.insert(0, sys.argv[1])
import lucent_volpath
scene = mi.load_string('''<scene version="3.0.0"><integrator type="lucent"/>
  <medium type="homogeneous" id="m"><rgb name="sigma_t" value="1 1 1"/><float name="scale" value="1"/>
    <rgb name="albedo" value="0.9"/></medium>
  <shape type="sphere"><float name="radius" value="15"/><ref name="interior" id="m"/>
    <bsdf type="roughdielectric"><float name="alpha" value="0.3"/></bsdf></shape>
  <emitter type="point"><point name="position" x="25" y="30" z="35"/></emitter></scene>''')
integ = scene.integrator()
n = 20000
rng = np.random.default_rng(0)
p = rng.normal(size=(n, 3))
p *= (15 * rng.random(n) ** (1 / 3) / np.linalg.norm(p, axis=1))[:, None]  # inside the sphere
x = mi.Point3f(*p.T)
em = dr.gather(mi.EmitterPtr, scene.emitters_dr(), mi.UInt32(0))
u = rng.random((3, n))
d, pdf, ok = integ._sample_proxy_direction(scene, x, mi.Float(0), em, mi.Float(u[0]),
                                           mi.Point2f(u[1], u[2]), mi.Bool(True))
pdf2 = integ._proxy_pdf(scene, x, mi.Float(0), em, d, ok)
ok, pdf, pdf2 = np.array(ok), np.array(pdf), np.array(pdf2)
rel = np.abs(pdf2[ok] / pdf[ok] - 1)
print(f"valid {ok.mean():.3f} max_rel {rel.max():.2e}")
sys.exit(0 if ok.mean() > 0.5 and rel.max() < 1e-3 else 1)
"""


def test_lucent_mis_densities_agree(tmp_path):
    """Unbiasedness of the two-strategy MIS needs p_B(d) to be the same number when strategy B
    samples d at x and when strategy P evaluates it for its own sample (the weights must sum to 1).
    On a sphere, with the light grazing at some proxy points, roughdielectric's sample() returns a
    non-zero pdf for directions whose pdf() is 0: using it biased point-lit spheres by up to 19 % in
    places (found by comparing with volpath). Here: 20k random x inside a sphere, every density of
    a sampled direction equals the re-evaluated one to 1e-3."""
    script = tmp_path / "pdf_check.py"
    script.write_text(PDF_CHECK)
    proc = subprocess.run([sys.executable, str(script), str(TOOLS)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
