"""glTF 2.0 (.gltf + .bin, or .glb) -> Wavefront OBJ, with numpy only.

Used by fetch_assets.py to derive the asset pack's OBJ files from the original downloads
(converter "gltf-obj" in tools/assets.toml). It reads exactly one triangle primitive with
POSITION, NORMAL and TEXCOORD_0 and writes it with one shared index per corner (`f i/i/i`),
vertex and triangle order unchanged, 6 decimals, like the OBJ files in the project mirror.

UVs are written as stored unless flip_v is set (v_obj = 1 - v_gltf). glTF puts the UV origin at
the top-left, OBJ at the bottom-left, so a conformant file needs flip_v; some exporters (the Lee
Perry-Smith GLB) already store bottom-left UVs and must not be flipped. trimesh is not used on
purpose: it always flips V on import.

Node transforms: a pure translation of the mesh node is baked into the positions (and noted in
the header). Any rotation/scale/matrix other than identity within float32 rounding (1e-6) is an
error, so a changed source cannot silently produce a differently oriented mesh. (The Lee
Perry-Smith node has scale (1, 1.0000001, 1.0000001), one float32 step from 1: it is treated as
identity, as the mirror's conversion did.)
"""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from urllib.parse import unquote

import numpy as np

GLB_MAGIC = b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942
COMPONENT = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32,
             5126: np.float32}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
TRIANGLES = 4


class GltfError(Exception):
    pass


def load(path: Path) -> tuple[dict, list[bytes]]:
    """The JSON document and its buffers (GLB BIN chunk, external files or data: URIs)."""
    data = Path(path).read_bytes()
    glb_bin = None
    if data[:4] == GLB_MAGIC:
        if len(data) < 20:
            raise GltfError("truncated GLB header")
        _, version, length = struct.unpack_from("<4sII", data, 0)
        if version != 2 or length > len(data):
            raise GltfError(f"unsupported GLB (version {version}, length {length}/{len(data)})")
        off, doc = 12, None
        while off + 8 <= length:
            clen, ctype = struct.unpack_from("<II", data, off)
            chunk = data[off + 8: off + 8 + clen]
            if ctype == CHUNK_JSON:
                doc = json.loads(chunk)
            elif ctype == CHUNK_BIN and glb_bin is None:
                glb_bin = chunk
            off += 8 + clen
        if doc is None:
            raise GltfError("GLB has no JSON chunk")
    else:
        doc = json.loads(data)
    buffers = []
    for i, b in enumerate(doc.get("buffers", [])):
        uri = b.get("uri")
        if uri is None:
            if glb_bin is None:
                raise GltfError(f"buffer {i} has no uri and there is no GLB BIN chunk")
            raw = glb_bin
        elif uri.startswith("data:"):
            raw = base64.b64decode(uri.split(",", 1)[1])
        else:
            ref = Path(unquote(uri))
            if ref.is_absolute() or ".." in ref.parts:
                raise GltfError(f"buffer {i}: unsafe uri {uri!r}")
            try:
                raw = (Path(path).parent / ref).read_bytes()
            except OSError as exc:
                raise GltfError(f"buffer {i}: cannot read {uri}: {exc.strerror}") from None
        if len(raw) < b["byteLength"]:
            raise GltfError(f"buffer {i} is {len(raw)} bytes, expected {b['byteLength']}")
        buffers.append(raw)
    return doc, buffers


def accessor(doc: dict, buffers: list[bytes], index: int) -> np.ndarray:
    """An accessor as an (count, ncomp) array (count,) for scalars; no sparse, no normalisation."""
    acc = doc["accessors"][index]
    if "sparse" in acc or "bufferView" not in acc:
        raise GltfError(f"accessor {index}: sparse or bufferView-less accessors are not supported")
    dtype = np.dtype(COMPONENT[acc["componentType"]]).newbyteorder("<")
    n, count = NCOMP[acc["type"]], acc["count"]
    view = doc["bufferViews"][acc["bufferView"]]
    buf = buffers[view["buffer"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    stride = view.get("byteStride") or n * dtype.itemsize
    end = start + (count - 1) * stride + n * dtype.itemsize if count else start
    if end > view.get("byteOffset", 0) + view["byteLength"] or end > len(buf):
        raise GltfError(f"accessor {index} runs past its buffer view")
    arr = np.ndarray((count, n), dtype=dtype, buffer=buf, offset=start, strides=(stride, dtype.itemsize))
    arr = np.array(arr)  # own, contiguous copy
    return arr[:, 0] if n == 1 else arr


def _node_matrix(node: dict) -> np.ndarray:
    if "matrix" in node:
        return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T  # column-major
    t = np.array(node.get("translation", [0, 0, 0]), dtype=np.float64)
    x, y, z, w = node.get("rotation", [0, 0, 0, 1])
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = r * np.array(node.get("scale", [1, 1, 1]), dtype=np.float64)
    m[:3, 3] = t
    return m


def read_mesh(path: Path) -> dict:
    """The single triangle mesh of the default scene: name, positions (float32, node transform
    not applied), normals, uvs (as stored), faces (int64, 0-based) and the node's translation."""
    doc, buffers = load(path)
    scene = doc.get("scenes", [{"nodes": list(range(len(doc.get("nodes", []))))}])[doc.get("scene", 0)]
    found = []

    def walk(i: int, parent: np.ndarray) -> None:
        node = doc["nodes"][i]
        m = parent @ _node_matrix(node)
        if "mesh" in node:
            found.append((node["mesh"], m))
        for c in node.get("children", []):
            walk(c, m)

    for i in scene.get("nodes", []):
        walk(i, np.eye(4))
    if len(found) != 1:
        raise GltfError(f"expected one mesh node in the default scene, found {len(found)}")
    mesh_index, m = found[0]
    mesh = doc["meshes"][mesh_index]
    if len(mesh["primitives"]) != 1:
        raise GltfError(f"mesh {mesh.get('name', mesh_index)!r} has {len(mesh['primitives'])} primitives")
    prim = mesh["primitives"][0]
    if prim.get("mode", TRIANGLES) != TRIANGLES:
        raise GltfError(f"primitive mode {prim['mode']} is not triangles")
    attrs = prim["attributes"]
    for key in ("POSITION", "NORMAL", "TEXCOORD_0"):
        if key not in attrs:
            raise GltfError(f"primitive has no {key}")
    if not np.allclose(m[:3, :3], np.eye(3), rtol=0, atol=1e-6):
        raise GltfError("mesh node has a rotation or scale; only translation is supported")
    pos = accessor(doc, buffers, attrs["POSITION"])
    nrm = accessor(doc, buffers, attrs["NORMAL"])
    uv = accessor(doc, buffers, attrs["TEXCOORD_0"])
    for key, a, n in (("POSITION", pos, 3), ("NORMAL", nrm, 3), ("TEXCOORD_0", uv, 2)):
        if a.dtype != np.float32 or a.ndim != 2 or a.shape[1] != n or len(a) != len(pos):
            raise GltfError(f"{key}: expected {len(pos)} float32 VEC{n}")
    idx = (accessor(doc, buffers, prim["indices"]).astype(np.int64) if "indices" in prim
           else np.arange(len(pos), dtype=np.int64))
    if idx.ndim != 1 or len(idx) % 3 or (len(idx) and (idx.min() < 0 or idx.max() >= len(pos))):
        raise GltfError("indices are not a valid triangle list")
    if not (np.isfinite(pos).all() and np.isfinite(nrm).all() and np.isfinite(uv).all()):
        raise GltfError("non-finite vertex data")
    return dict(name=mesh.get("name", f"mesh{mesh_index}"), positions=pos, normals=nrm, uvs=uv,
                faces=idx.reshape(-1, 3), translation=m[:3, 3].copy(), glb=_is_glb(path))


def _is_glb(path: Path) -> bool:
    with open(path, "rb") as fh:
        return fh.read(4) == GLB_MAGIC


def obj_text(mesh: dict, *, file_name: str, source_name: str, mtllib: str, material: str,
             flip_v: bool, comment: str = "") -> str:
    """The OBJ file text. Values go through float64 (exact for float32 input) and Python's
    correctly rounded '%.6f', so the text does not depend on the numpy version."""
    t = mesh["translation"]
    pos = mesh["positions"].astype(np.float64)
    baked = bool(np.any(t != 0))
    if baked:
        pos = pos + t
    uv = mesh["uvs"].astype(np.float64)
    if flip_v:
        uv[:, 1] = 1.0 - uv[:, 1]
    nv, nt = len(pos), len(mesh["faces"])
    kind = "glTF 2.0 binary" if mesh["glb"] else "glTF 2.0"
    out = [f"# {file_name} converted from {source_name} ({kind}) -> Wavefront OBJ",
           f"# {nv} vertices, {nt} triangles; per-vertex position/uv/normal share one index."]
    if baked:
        out.append(f"# glTF node translation {[float(x) for x in t]} has been baked into the positions.")
    out += [f"# {line}".rstrip() for line in comment.strip("\n").splitlines()]
    out += [f"mtllib {mtllib}", f"o {mesh['name']}"]
    out += ["v %.6f %.6f %.6f" % tuple(p) for p in pos.tolist()]
    out += ["vt %.6f %.6f" % tuple(p) for p in uv.tolist()]
    out += ["vn %.6f %.6f %.6f" % tuple(p) for p in mesh["normals"].astype(np.float64).tolist()]
    out += [f"usemtl {material}", "s 1"]
    out += ["f {0}/{0}/{0} {1}/{1}/{1} {2}/{2}/{2}".format(*f) for f in (mesh["faces"] + 1).tolist()]
    return "\n".join(out) + "\n"
