#!/usr/bin/env python3
"""Install Lucent's asset pack into assets/ (git-ignored), which scenes refer to as @assets/...

    python3 tools/fetch_assets.py                      # download from the original sources
    python3 tools/fetch_assets.py --from ../shared/assets   # install from a local mirror (CI)

Every file is listed once in tools/assets.toml with its sha256. A file already
installed with the right checksum is skipped, so running it again is cheap.
Each file is verified after copying or downloading; a missing or corrupt file
is reported by name and the exit status is 1 (2 for bad arguments or a broken
manifest). The credits for the pack are written to assets/CREDITS.md (the
same text as CREDITS.md at the repository root).

Download mode: files with a ``url`` come from the original public source (raw
files at a pinned commit). The OBJ/MTL conversions (``derived_from``) are then
written from the installed originals with the manifest's ``converter`` (and in
mirror mode when the mirror lacks them); they are byte-identical to the
mirror's files, so their checksums are verified too. The SOURCE.md notes
(``mirror_only``) exist only in the project mirror; download mode skips them.
Only the standard library is used, except that deriving an OBJ needs numpy
(tools/gltf_obj.py, imported only then; the .venv has it).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import sys
import tomllib
import urllib.error
import urllib.request
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
MANIFEST = HERE / "assets.toml"
TIMEOUT_S = 60
CONVERTERS = {"gltf-obj": ("mtllib", "material", "flip_v"), "text": ("text",)}


class ManifestError(Exception):
    pass


def load_manifest(path: Path = MANIFEST) -> list[dict]:
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ManifestError(f"{path}: {exc}") from None
    assets = data.get("asset", [])
    for a in assets:
        for key in ("name", "title", "licence", "credit", "terms", "file"):
            if key not in a:
                raise ManifestError(f"{path}: asset {a.get('name', '?')} has no {key!r}")
        for f in a["file"]:
            if "path" not in f or "sha256" not in f:
                raise ManifestError(f"{path}: asset {a['name']}: file entry without path/sha256")
            if Path(f["path"]).is_absolute() or ".." in Path(f["path"]).parts:
                raise ManifestError(f"{path}: asset {a['name']}: unsafe path {f['path']!r}")
        paths = {f["path"] for f in a["file"]}
        for f in a["file"]:
            if "derived_from" not in f:
                continue
            where = f"{path}: asset {a['name']}: {f['path']}"
            srcs = f["derived_from"]
            if not (isinstance(srcs, list) and srcs and all(s in paths and s != f["path"] for s in srcs)):
                raise ManifestError(f"{where}: derived_from must list other files of the asset")
            if any("derived_from" in g for g in a["file"] if g["path"] in srcs):
                raise ManifestError(f"{where}: derived_from must name original (not derived) files")
            if f.get("converter") not in CONVERTERS:
                raise ManifestError(f"{where}: converter must be one of {sorted(CONVERTERS)}")
            for key in CONVERTERS[f["converter"]]:
                if key not in f:
                    raise ManifestError(f"{where}: converter {f['converter']!r} needs {key!r}")
    return assets


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def credits_text(assets: list[dict]) -> str:
    out = [
        "# Credits for the Lucent asset pack\n",
        "\n",
        "These assets are not part of the repository. `tools/fetch_assets.py` installs them into\n",
        "`assets/`. Each is used under the terms below. The Stanford models are **not** under an open\n",
        "licence: research and non-commercial use only, with credit to the Stanford Computer Graphics\n",
        "Laboratory.\n",
    ]
    for a in assets:
        out += [
            "\n",
            f"## {a['title']} (`assets/{a['name']}/`)\n",
            "\n",
            f"- **Credit:** {a['credit']}\n",
            f"- **Licence:** {a['licence']} ({a['licence_url']})\n",
        ]
        if "repository" in a:
            out.append(f"- **Copied from:** {a['repository']} at commit `{a['commit']}`\n")
        out += ["\n", a["terms"].strip() + "\n"]
    return "".join(out)


def install_file(src: Path, dest: Path) -> None:
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(dest.name + ".part")
    shutil.copyfile(src, tmp)
    os.replace(tmp, dest)


def download(url: str, dest: Path) -> None:
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(dest.name + ".part")
    req = urllib.request.Request(url, headers={"User-Agent": "lucent-fetch-assets/1"})
    with urllib.request.urlopen(req, timeout=TIMEOUT_S) as resp, open(tmp, "wb") as fh:
        shutil.copyfileobj(resp, fh)
    os.replace(tmp, dest)


class DeriveError(Exception):
    pass


def derive(asset_dir: Path, f: dict, dest: Path) -> None:
    """Write the derived file `f` to `dest` from its sources in asset_dir (installed, verified)."""
    if f["converter"] == "text":
        data = f["text"].encode("utf-8")
    else:  # "gltf-obj"
        if str(HERE) not in sys.path:
            sys.path.insert(0, str(HERE))
        try:
            import gltf_obj
        except ImportError as exc:
            raise DeriveError(f"the gltf-obj converter needs numpy ({exc}); "
                              f"run this with .venv/bin/python") from None
        src = asset_dir / f["derived_from"][0]
        try:
            mesh = gltf_obj.read_mesh(src)
        except (gltf_obj.GltfError, OSError, ValueError, KeyError, IndexError, TypeError) as exc:
            raise DeriveError(f"cannot read {src.name}: {type(exc).__name__}: {exc}") from None
        data = gltf_obj.obj_text(mesh, file_name=Path(f["path"]).name, source_name=src.name,
                                 mtllib=f["mtllib"], material=f["material"],
                                 flip_v=bool(f["flip_v"]), comment=f.get("comment", "")).encode("ascii")
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(dest.name + ".part")
    tmp.write_bytes(data)
    os.replace(tmp, dest)


def run(dest_root: Path, mirror: Path | None, assets: list[dict], only: set[str] | None,
        log=print) -> int:
    """Install; return the number of problems (0 = success)."""
    problems = 0
    installed = skipped = 0
    for a in assets:
        if only and a["name"] not in only:
            continue
        # Originals first: derived files are written from the installed originals.
        for f in sorted(a["file"], key=lambda f: "derived_from" in f):
            rel = Path(a["name"]) / f["path"]
            dest = dest_root / rel
            name = f"{a['name']}/{f['path']}"
            if dest.is_file() and sha256_of(dest) == f["sha256"]:
                skipped += 1
                continue
            in_mirror = mirror is not None and (mirror / rel).is_file()
            if mirror is not None and (in_mirror or "derived_from" not in f):
                how = "copying"
                src = mirror / rel
                if not in_mirror:
                    log(f"fetch_assets: error: {name}: missing in mirror {mirror}")
                    problems += 1
                    continue
                if sha256_of(src) != f["sha256"]:
                    log(f"fetch_assets: error: {name}: checksum mismatch in mirror {mirror} "
                        f"(corrupt or changed file)")
                    problems += 1
                    continue
                install_file(src, dest)
            elif "derived_from" in f:  # download mode, or not in the mirror
                how = f"deriving with converter {f['converter']!r}"
                sha = {g["path"]: g["sha256"] for g in a["file"]}
                bad = [s for s in f["derived_from"]
                       if not ((dest_root / a["name"] / s).is_file()
                               and sha256_of(dest_root / a["name"] / s) == sha[s])]
                try:
                    if bad:
                        raise DeriveError(f"{', '.join(bad)} not installed (see above)")
                    derive(dest_root / a["name"], f, dest)
                except DeriveError as exc:
                    log(f"fetch_assets: error: {name}: cannot derive it from "
                        f"{', '.join(f['derived_from'])}: {exc}")
                    problems += 1
                    continue
            elif "url" in f:
                how = "download"
                try:
                    download(f["url"], dest)
                except (urllib.error.URLError, OSError, TimeoutError) as exc:
                    reason = getattr(exc, "reason", exc)
                    log(f"fetch_assets: error: {name}: download failed from {f['url']}: {reason}")
                    problems += 1
                    continue
            else:
                log(f"fetch_assets: note: {name}: provenance notes, only in the project mirror; skipped")
                continue
            if sha256_of(dest) != f["sha256"]:
                log(f"fetch_assets: error: {name}: checksum mismatch after {how}")
                dest.unlink()
                problems += 1
                continue
            installed += 1
    dest_root.mkdir(parents=True, exist_ok=True)
    (dest_root / "CREDITS.md").write_text(credits_text(assets), encoding="utf-8")
    log(f"fetch_assets: {installed} installed, {skipped} already up to date, {problems} problems; "
        f"credits in {dest_root / 'CREDITS.md'}")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Install the Lucent asset pack into assets/.")
    ap.add_argument("--from", dest="mirror", type=Path, default=None,
                    help="install from a local mirror folder instead of downloading "
                         "(CI: ../shared/assets)")
    ap.add_argument("--dest", type=Path, default=REPO / "assets",
                    help="where to install (default: assets/ in the repository root)")
    ap.add_argument("--manifest", type=Path, default=MANIFEST, help=argparse.SUPPRESS)
    ap.add_argument("--only", action="append", default=None, metavar="ASSET",
                    help="install only this asset (repeatable), e.g. stanford-bunny")
    args = ap.parse_args(argv)
    try:
        assets = load_manifest(args.manifest)
    except ManifestError as exc:
        print(f"fetch_assets: error: {exc}", file=sys.stderr)
        return 2
    if args.mirror is not None and not args.mirror.is_dir():
        print(f"fetch_assets: error: mirror {args.mirror} is not a folder", file=sys.stderr)
        return 2
    names = {a["name"] for a in assets}
    if args.only and not set(args.only) <= names:
        print(f"fetch_assets: error: unknown asset(s) {sorted(set(args.only) - names)}; "
              f"known: {sorted(names)}", file=sys.stderr)
        return 2
    problems = run(args.dest, args.mirror, assets, set(args.only) if args.only else None,
                   log=lambda m: print(m, file=sys.stderr if "error" in m else sys.stdout))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
