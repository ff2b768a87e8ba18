"""tools/fetch_assets.py from a local mirror: good, corrupt, missing, idempotent."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from conftest import REPO, TOOLS, mirror_root

sys.path.insert(0, str(TOOLS))
import fetch_assets  # noqa: E402


@pytest.fixture
def mirror_copy(tmp_path):
    dst = tmp_path / "mirror"
    shutil.copytree(mirror_root(), dst)
    return dst


def fetch(mirror, dest):
    return subprocess.run([sys.executable, str(TOOLS / "fetch_assets.py"), "--from", str(mirror),
                           "--dest", str(dest)], capture_output=True, text=True, timeout=300)


def test_manifest_matches_mirror_layout():
    assets = fetch_assets.load_manifest()
    assert [a["name"] for a in assets] == ["lee-perry-smith", "marble-bust-01", "stanford-bunny",
                                           "stanford-dragon"]
    for a in assets:
        for f in a["file"]:
            assert len(f["sha256"]) == 64
            assert ("url" in f) + ("derived_from" in f) + bool(f.get("mirror_only")) == 1, f
            if "url" in f:
                assert a["commit"] in f["url"] and f["url"].endswith("/" + f["path"])


def test_good_mirror_installs_and_writes_credits(mirror_copy, tmp_path):
    dest = tmp_path / "assets"
    proc = fetch(mirror_copy, dest)
    assert proc.returncode == 0, proc.stderr
    assert (dest / "marble-bust-01" / "textures" / "marble_bust_01_diff_4k.jpg").is_file()
    assert (dest / "stanford-bunny" / "bunny.obj").is_file()
    credits = (dest / "CREDITS.md").read_text()
    assert "Lee Perry-Smith" in credits and "CC BY 3.0" in credits
    assert "Rico Cilliers" in credits and "CC0" in credits
    assert "Stanford Bunny, courtesy of the Stanford University Computer Graphics Laboratory" in credits
    assert "Stanford Dragon" in credits and "commercial" in credits
    # The committed CREDITS.md at the repository root is the same text.
    assert (REPO / "CREDITS.md").read_text() == credits
    # Idempotent: a second run installs nothing.
    again = fetch(mirror_copy, dest)
    assert again.returncode == 0 and "0 installed, 21 already up to date" in again.stdout


def test_corrupt_and_missing_files_are_named(mirror_copy, tmp_path):
    corrupt = mirror_copy / "stanford-dragon" / "dragon.obj"
    data = bytearray(corrupt.read_bytes())
    data[1000] ^= 0xFF
    corrupt.write_bytes(bytes(data))
    (mirror_copy / "lee-perry-smith" / "Map-COL.jpg").unlink()
    dest = tmp_path / "assets"
    proc = fetch(mirror_copy, dest)
    assert proc.returncode != 0
    assert "stanford-dragon/dragon.obj" in proc.stderr and "checksum" in proc.stderr
    assert "lee-perry-smith/Map-COL.jpg" in proc.stderr and "missing" in proc.stderr
    assert not (dest / "stanford-dragon" / "dragon.obj").exists()
    assert (dest / "stanford-bunny" / "bunny.obj").is_file()  # the good files still install


def test_corrupt_installed_file_is_replaced(mirror_copy, tmp_path):
    dest = tmp_path / "assets"
    assert fetch(mirror_copy, dest).returncode == 0
    (dest / "stanford-bunny" / "bunny.obj").write_text("not a bunny")
    proc = fetch(mirror_copy, dest)
    assert proc.returncode == 0 and "1 installed, 20 already up to date" in proc.stdout
    assert fetch_assets.sha256_of(dest / "stanford-bunny" / "bunny.obj") == \
        "3ecd87236a8b0b9753f21cd3c76736e88f93bf6f5a5f597016b9617dcd9fd122"


def test_download_failure_is_reported(tmp_path, monkeypatch):
    def boom(url, dest):
        raise fetch_assets.urllib.error.URLError("no network")

    monkeypatch.setattr(fetch_assets, "download", boom)
    msgs = []
    assets = [a for a in fetch_assets.load_manifest() if a["name"] == "stanford-bunny"]
    problems = fetch_assets.run(tmp_path / "a", None, assets, None, log=msgs.append)
    assert problems == 1
    assert any("stanford-bunny/bunny.obj: download failed" in m and "no network" in m for m in msgs)
