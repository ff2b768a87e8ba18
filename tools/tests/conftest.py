"""Shared fixtures: find the asset mirror and unwrap the Stanford bunny once per session."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

TOOLS = Path(__file__).resolve().parents[1]
REPO = TOOLS.parent
sys.path.insert(0, str(TOOLS))

BUNNY_SCALE_MM = 50.0
RES = 1024


def assets_root() -> Path:
    """LUCENT_ASSETS, else assets/ in the repo, else ../shared/assets (the CI mirror)."""
    candidates = []
    if os.environ.get("LUCENT_ASSETS"):
        candidates.append(Path(os.environ["LUCENT_ASSETS"]))
    candidates += [REPO / "assets", REPO.parent / "shared" / "assets"]
    for c in candidates:
        if (c / "stanford-bunny" / "bunny.obj").is_file():
            return c
    pytest.fail("Stanford bunny not found: set LUCENT_ASSETS or run tools/fetch_assets.py "
                f"(looked in {', '.join(map(str, candidates))})")


def mirror_root() -> Path:
    """A full mirror for the fetch_assets tests (must hold every manifest file)."""
    for c in ([Path(os.environ["LUCENT_ASSETS"])] if os.environ.get("LUCENT_ASSETS") else []) + [
            REPO.parent / "shared" / "assets", REPO / "assets"]:
        if (c / "marble-bust-01" / "textures").is_dir():
            return c
    pytest.fail("no asset mirror found for the fetch_assets tests")


def read_obj_arrays(path: Path):
    """Positions, UVs, per-face position and UV indices of an OBJ (triangles)."""
    v, vt, fv, ft = [], [], [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                v.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("vt "):
                vt.append([float(x) for x in line.split()[1:3]])
            elif line.startswith("f "):
                corners = [c.split("/") for c in line.split()[1:]]
                fv.append([int(c[0]) - 1 for c in corners])
                ft.append([int(c[1]) - 1 if len(c) > 1 and c[1] else -1 for c in corners])
    return (np.array(v, dtype=np.float64), np.array(vt, dtype=np.float64).reshape(-1, 2),
            np.array(fv, dtype=np.int64), np.array(ft, dtype=np.int64))


@pytest.fixture(scope="session")
def bunny(tmp_path_factory):
    """Unwrap the bunny through the CLI, as the setup does (padding for the skin-wide blur)."""
    src = assets_root() / "stanford-bunny" / "bunny.obj"
    out = tmp_path_factory.mktemp("unwrap") / "bunny_uv.obj"
    proc = subprocess.run(
        [sys.executable, str(TOOLS / "unwrap.py"), str(src), str(out), "--resolution", str(RES),
         "--scale", str(BUNNY_SCALE_MM), "--no-check", "--quiet"],
        capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    import unwrap

    padding = int(proc.stdout.split("padding ")[1].split(" texels")[0])
    return dict(src=src, out=out, report=proc.stdout, padding=padding,
                charts=np.loadtxt(out.with_suffix(".charts.txt"), dtype=np.int64),
                default_padding_mm=unwrap.DEFAULT_PADDING_MM)
