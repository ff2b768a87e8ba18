"""Derived asset files (OBJ/MTL conversions): rebuilt from the originals, they equal the mirror's
files byte for byte (and numerically); download mode and a mirror without them both derive them."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import TOOLS, mirror_root

sys.path.insert(0, str(TOOLS))
import fetch_assets  # noqa: E402
import gltf_obj  # noqa: E402

MANIFEST = fetch_assets.load_manifest()
DERIVED = [(a["name"], f) for a in MANIFEST for f in a["file"] if "derived_from" in f]
BUST_TRANSLATION = np.array([0.0, 0.028335653245449066, 0.0])


def read_obj(path: Path) -> dict:
    """v, vt, vn and the f i/j/k triples (0-based) of an OBJ with triangles."""
    rows = {"v": [], "vt": [], "vn": [], "f": []}
    for line in path.read_text().splitlines():
        key, _, rest = line.partition(" ")
        if key == "f":
            rows["f"].append([int(x) - 1 for c in rest.split() for x in c.split("/")])
        elif key in rows:
            rows[key].append([float(x) for x in rest.split()])
    return {k: np.array(v) for k, v in rows.items()}


def derive_from_mirror(asset: str, f: dict, tmp_path: Path) -> Path:
    work = tmp_path / asset
    work.mkdir(parents=True, exist_ok=True)
    for src in f["derived_from"]:
        shutil.copyfile(mirror_root() / asset / src, work / src)
    out = tmp_path / "out" / asset / f["path"]
    fetch_assets.derive(work, f, out)
    return out


def test_manifest_lists_the_four_conversions():
    assert sorted(f"{a}/{f['path']}" for a, f in DERIVED) == [
        "lee-perry-smith/LeePerrySmith.mtl", "lee-perry-smith/LeePerrySmith.obj",
        "marble-bust-01/marble_bust_01.mtl", "marble-bust-01/marble_bust_01.obj"]
    objs = {a: f for a, f in DERIVED if f["converter"] == "gltf-obj"}
    assert objs["lee-perry-smith"]["flip_v"] is False and objs["marble-bust-01"]["flip_v"] is True


@pytest.mark.parametrize("asset,f", DERIVED, ids=[f"{a}/{f['path']}" for a, f in DERIVED])
def test_derived_file_is_byte_identical_to_mirror(asset, f, tmp_path):
    out = derive_from_mirror(asset, f, tmp_path)
    ref = mirror_root() / asset / f["path"]
    if f["converter"] == "gltf-obj":  # numerically first, so a failure says what differs
        got, want = read_obj(out), read_obj(ref)
        for key in ("v", "vt", "vn"):
            assert got[key].shape == want[key].shape, key
            assert np.abs(got[key] - want[key]).max() <= 1e-6, key
        assert np.array_equal(got["f"], want["f"])
    assert out.read_bytes() == ref.read_bytes()
    assert fetch_assets.sha256_of(out) == f["sha256"]


def test_uv_and_translation_conventions_of_the_mirror_objs():
    """Independent of the writer: the mirror's OBJs follow SOURCE.md's conventions."""
    head = gltf_obj.read_mesh(mirror_root() / "lee-perry-smith" / "LeePerrySmith.glb")
    obj = read_obj(mirror_root() / "lee-perry-smith" / "LeePerrySmith.obj")
    assert np.abs(obj["v"] - head["positions"]).max() <= 1e-6
    assert np.abs(obj["vt"] - head["uvs"]).max() <= 1e-6  # TEXCOORD_0 unchanged
    assert np.abs(obj["vn"] - head["normals"]).max() <= 1e-6
    assert np.array_equal(obj["f"][:, 0::3], head["faces"])

    bust = gltf_obj.read_mesh(mirror_root() / "marble-bust-01" / "marble_bust_01_4k.gltf")
    assert np.array_equal(bust["translation"], BUST_TRANSLATION)
    obj = read_obj(mirror_root() / "marble-bust-01" / "marble_bust_01.obj")
    assert np.abs(obj["v"] - (bust["positions"] + BUST_TRANSLATION)).max() <= 1e-6
    assert np.abs(obj["vt"][:, 0] - bust["uvs"][:, 0]).max() <= 1e-6
    assert np.abs(obj["vt"][:, 1] - (1.0 - bust["uvs"][:, 1])).max() <= 1e-6  # v flipped
    assert np.abs(obj["vn"] - bust["normals"]).max() <= 1e-6
    assert np.array_equal(obj["f"][:, 0::3], bust["faces"])
    assert len(bust["positions"]) == 9746 and len(bust["faces"]) == 17456


def fake_download(url: str, dest: Path) -> None:
    """Serve a manifest url from the mirror, as the original source would."""
    for a in MANIFEST:
        for f in a["file"]:
            if f.get("url") == url:
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(mirror_root() / a["name"] / f["path"], dest)
                return
    raise AssertionError(url)


def test_download_mode_derives_the_conversions(tmp_path, monkeypatch):
    monkeypatch.setattr(fetch_assets, "download", fake_download)
    msgs = []
    assets = [a for a in MANIFEST if a["name"] in ("lee-perry-smith", "marble-bust-01")]
    assert fetch_assets.run(tmp_path, None, assets, None, log=msgs.append) == 0, msgs
    for asset, f in DERIVED:
        assert fetch_assets.sha256_of(tmp_path / asset / f["path"]) == f["sha256"]
    assert not any("error" in m for m in msgs)
    assert sum("SOURCE.md: provenance notes" in m for m in msgs) == 2
    assert "15 installed, 0 already up to date, 0 problems" in msgs[-1]


def test_network_failure_is_one_line_per_file_and_exit_1(tmp_path, monkeypatch, capsys):
    def boom(url, dest):
        raise fetch_assets.urllib.error.URLError("no network")

    monkeypatch.setattr(fetch_assets, "download", boom)
    assert fetch_assets.main(["--dest", str(tmp_path / "a")]) == 1
    errors = capsys.readouterr().err.splitlines()
    wanted = [f"{a['name']}/{f['path']}" for a in MANIFEST for f in a["file"] if not f.get("mirror_only")]
    assert len(errors) == len(wanted) == 17
    for name in wanted:
        assert sum(line.startswith(f"fetch_assets: error: {name}: ") for line in errors) == 1, name
    assert all("download failed" in e and "no network" in e or "not installed" in e for e in errors)


def test_mirror_without_conversions_derives_them(tmp_path):
    mirror = tmp_path / "mirror"
    shutil.copytree(mirror_root(), mirror,
                    ignore=shutil.ignore_patterns(*{f["path"] for _, f in DERIVED}))
    assert not (mirror / "lee-perry-smith" / "LeePerrySmith.obj").exists()
    dest = tmp_path / "assets"
    proc = subprocess.run([sys.executable, str(TOOLS / "fetch_assets.py"), "--from", str(mirror),
                           "--dest", str(dest)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "21 installed, 0 already up to date, 0 problems" in proc.stdout
    for asset, f in DERIVED:
        assert fetch_assets.sha256_of(dest / asset / f["path"]) == f["sha256"]


def test_rotated_mesh_node_is_refused(tmp_path):
    src = mirror_root() / "marble-bust-01"
    text = (src / "marble_bust_01_4k.gltf").read_text()
    assert '"translation"' in text
    rotated = text.replace('"translation"', '"rotation" : [0, 0.7071068, 0, 0.7071068], "translation"', 1)
    (tmp_path / "bust.gltf").write_text(rotated)
    shutil.copyfile(src / "marble_bust_01.bin", tmp_path / "marble_bust_01.bin")
    with pytest.raises(gltf_obj.GltfError, match="rotation or scale"):
        gltf_obj.read_mesh(tmp_path / "bust.gltf")


def test_manifest_rejects_unknown_converter(tmp_path):
    text = (TOOLS / "assets.toml").read_text().replace('converter = "text"', 'converter = "magic"', 1)
    (tmp_path / "assets.toml").write_text(text)
    with pytest.raises(fetch_assets.ManifestError, match="converter must be one of"):
        fetch_assets.load_manifest(tmp_path / "assets.toml")
