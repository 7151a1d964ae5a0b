"""Mesh readers side by side: ombrage's own (io/meshes.py) against trimesh, plyfile and meshio.

    python3 benchmarks/mesh_readers.py [--meshes ../shared/data/meshes] [--repeat 3] [--out benchmarks/results]

For every file (the OBJ files of --meshes, and generated ones: a large grid as OBJ with
per-corner UVs and normals, as binary and ASCII PLY, as OFF; a PLY of quads, one of
triangle strips, one with vertex colours) and every reader that reads its format: the
load time (best of --repeat, in one process per reader, after a warm-up load), the peak
memory the load allocates (tracemalloc, a separate pass: numpy reports its arrays to it),
and what the reader kept (triangles, vertices, normals, UVs, colours). Then each reader's
message for a few broken files. Writes mesh_readers.md and mesh_readers.json to --out
(docs/meshes.md quotes them). Needs: pip install plyfile meshio (not dependencies of
ombrage). The numbers are reported, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

READERS = ("ombrage", "trimesh", "plyfile", "meshio")
FORMATS = {"ombrage": (".obj", ".ply", ".off"), "trimesh": (".obj", ".ply", ".off"), "plyfile": (".ply",),
           "meshio": (".obj", ".ply", ".off")}


# --- the readers, each returning what it kept -------------------------------------------

def _kept(triangles, vertices, normals, uvs, colors) -> dict:
    return {"triangles": int(triangles), "vertices": int(vertices), "normals": bool(normals), "uvs": bool(uvs),
            "colors": bool(colors)}


def read_ombrage(path):
    from ombrage.io.meshes import load_mesh

    parts = load_mesh(path)
    return _kept(sum(len(p.faces) for p in parts), sum(len(p.positions) for p in parts),
                 all(p.normals is not None for p in parts), all(p.uvs is not None for p in parts),
                 all(p.colors is not None for p in parts))


def read_trimesh(path):
    import trimesh

    loaded = trimesh.load(path, process=False, maintain_order=True)
    meshes = list(loaded.geometry.values()) if isinstance(loaded, trimesh.Scene) else [loaded]
    faces = sum(len(m.faces) for m in meshes)
    return _kept(faces, sum(len(m.vertices) for m in meshes),
                 all("vertex_normals" in m._cache.cache for m in meshes),
                 all(getattr(m.visual, "uv", None) is not None for m in meshes),
                 all(m.visual.kind == "vertex" for m in meshes))


def read_plyfile(path):
    from plyfile import PlyData

    ply = PlyData.read(str(path))
    vertex = ply["vertex"]
    names = vertex.data.dtype.names
    triangles = 0
    for name in ("face", "tristrips"):
        if name in ply:
            lists = ply[name].data[ply[name].data.dtype.names[0]]
            counts = np.fromiter(map(len, lists), np.int64, len(lists))
            triangles += int((counts - 2).clip(0).sum()) if name == "face" else int(np.sum(counts) - 2 * len(lists))
    return _kept(triangles, len(vertex.data), "nx" in names, "u" in names or "s" in names or "texture_u" in names,
                 "red" in names)


def read_meshio(path):
    import meshio

    mesh = meshio.read(path)
    triangles = sum(len(c.data) * (c.data.shape[1] - 2) for c in mesh.cells
                    if c.type in ("triangle", "quad", "polygon"))
    data = mesh.point_data
    return _kept(triangles, len(mesh.points), any("normal" in k.lower() for k in data),
                 any("uv" in k.lower() or "tex" in k.lower() for k in data),
                 any(k.lower() in ("red", "rgb", "color", "colors") for k in data))


# --- the files ---------------------------------------------------------------------------

def grid(n: int):
    """An n x n grid of quads (2 n^2 triangles), wavy, with per-vertex UVs and normals."""
    t = np.linspace(0, 1, n + 1)
    u, v = np.meshgrid(t, t)
    p = np.stack([u, v, 0.05 * np.sin(8 * u) * np.cos(8 * v)], axis=-1).reshape(-1, 3)
    k = np.arange(n * n)
    i, j = k // n, k % n
    a, b, c, d = i * (n + 1) + j, i * (n + 1) + j + 1, (i + 1) * (n + 1) + j + 1, (i + 1) * (n + 1) + j
    quads = np.stack([a, b, c, d], axis=1)
    normals = np.tile([0.0, 0.0, 1.0], (len(p), 1))
    return p, quads, normals, np.stack([u, v], -1).reshape(-1, 2)


def write_obj(path, p, polys, normals=None, uvs=None):
    with open(path, "w") as fh:
        fh.write("".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in p))
        if uvs is not None:
            fh.write("".join(f"vt {s:.6f} {t:.6f}\n" for s, t in uvs))
        if normals is not None:
            fh.write("".join(f"vn {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in normals))
        for poly in np.asarray(polys) + 1:
            fh.write("f " + " ".join(f"{k}/{k}/{k}" if uvs is not None else str(k) for k in poly) + "\n")


def write_ply(path, p, polys, binary=True, colors=None, element="face"):
    header = ["ply", f"format {'binary_little_endian' if binary else 'ascii'} 1.0", f"element vertex {len(p)}",
              "property float x", "property float y", "property float z"]
    if colors is not None:
        header += ["property uchar red", "property uchar green", "property uchar blue"]
    header += [f"element {element} {len(polys)}", "property list uchar int vertex_indices", "end_header"]
    with open(path, "wb") as fh:
        fh.write(("\n".join(header) + "\n").encode())
        if binary:
            if colors is None:
                fh.write(np.asarray(p, "<f4").tobytes())
            else:
                row = np.dtype([("p", "<f4", 3), ("c", "u1", 3)])
                fh.write(np.rec.fromarrays([np.asarray(p, "<f4"), np.asarray(colors, "u1")], dtype=row).tobytes())
            polys = np.asarray(polys)
            row = np.dtype([("n", "u1"), ("i", "<i4", polys.shape[1])])
            fh.write(np.rec.fromarrays([np.full(len(polys), polys.shape[1]), polys], dtype=row).tobytes())
        else:
            for k, q in enumerate(p):
                extra = "" if colors is None else " " + " ".join(map(str, colors[k]))
                fh.write(f"{q[0]:.6f} {q[1]:.6f} {q[2]:.6f}{extra}\n".encode())
            for poly in polys:
                fh.write((f"{len(poly)} " + " ".join(map(str, poly)) + "\n").encode())


def write_off(path, p, polys):
    with open(path, "w") as fh:
        fh.write(f"OFF\n{len(p)} {len(polys)} 0\n")
        fh.write("".join(f"{x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in p))
        fh.write("".join(f"{len(q)} " + " ".join(map(str, q)) + "\n" for q in polys))


def generated(folder: Path) -> list:
    """The generated files (name, path)."""
    p, quads, normals, uvs = grid(700)                          # 980,000 triangles
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    out = []
    for name, write in [("grid-uv-normals.obj", lambda f: write_obj(f, p, tris, normals, uvs)),
                        ("grid.ply", lambda f: write_ply(f, p, tris)),
                        ("grid-ascii.ply", lambda f: write_ply(f, p, tris, binary=False)),
                        ("grid.off", lambda f: write_off(f, p, tris)),
                        ("grid-quads.ply", lambda f: write_ply(f, p, quads)),
                        ("grid-colours.ply", lambda f: write_ply(f, p, tris, colors=(p * 255).astype(np.uint8))),
                        ("strips.ply", lambda f: write_ply(f, p[:4], [[0, 1, 3, 2]], element="tristrips"))]:
        write(folder / name)
        out.append((name, folder / name))
    return out


def broken(folder: Path) -> list:
    """(what, path) of broken files for the message comparison."""
    cases = [("OBJ: face index past the vertices (line 4)", "bad-index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
             ("OBJ: a word for a number (line 2)", "bad-number.obj", "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n"),
             ("PLY: binary, cut short", "cut.ply", None),
             ("OFF: fewer faces than its header says", "short.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")]
    out = []
    for what, name, text in cases:
        path = folder / name
        if text is None:
            write_ply(path, np.eye(3), [[0, 1, 2]] * 50)
            path.write_bytes(path.read_bytes()[:-100])
        else:
            path.write_text(text)
        out.append((what, path))
    return out


# --- measuring (one process per reader) ---------------------------------------------------

def worker(reader: str, paths: list, repeat: int) -> dict:
    """{path: {"seconds", "peak_mib", "kept"} or {"error"}} for one reader, in this process."""
    read = globals()[f"read_{reader}"]
    out = {}
    for path in paths:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                kept = read(path)                                    # warm-up (imports, numba)
                best = min(_timed(read, path) for _ in range(repeat))
                tracemalloc.start()
                read(path)
                peak = tracemalloc.get_traced_memory()[1]
                tracemalloc.stop()
            out[str(path)] = {"seconds": best, "peak_mib": peak / 2**20, "kept": kept}
        except BaseException as e:                  # the message is the result (meshio may raise SystemExit)
            if tracemalloc.is_tracing():
                tracemalloc.stop()
            out[str(path)] = {"error": f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"[:160]}
    return out


def _timed(read, path) -> float:
    t = time.perf_counter()
    read(path)
    return time.perf_counter() - t


def run_reader(reader: str, paths: list, repeat: int) -> dict:
    code = (f"import json, sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import mesh_readers as m; "
            f"print(json.dumps(m.worker({reader!r}, {[str(p) for p in paths]!r}, {repeat})))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=3600)
    if done.returncode:
        return {str(p): {"error": f"the reader's process failed: {done.stderr.strip()[-200:]}"} for p in paths}
    return json.loads(done.stdout.strip().splitlines()[-1])


def _cell(result: dict | None) -> str:
    if result is None:
        return "-"
    if "error" in result:
        return "fails"
    k = result["kept"]
    keeps = "".join(flag for flag, on in (("N", k["normals"]), ("T", k["uvs"]), ("C", k["colors"])) if on)
    return f"{result['seconds'] * 1000:.0f} ms, {result['peak_mib']:.0f} MiB, {k['triangles']} tri {keeps}".rstrip()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--meshes", default=str(Path(__file__).resolve().parents[2] / "shared" / "data" / "meshes"))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results"))
    parser.add_argument("--readers", default=",".join(READERS), help="comma-separated, among " + ", ".join(READERS))
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        files = [(p.name, p) for p in sorted(Path(args.meshes).glob("*.obj"))] + generated(folder)
        bad = broken(folder)
        results = {}
        for reader in args.readers.split(","):
            paths = [p for _, p in files + bad if p.suffix in FORMATS[reader]]
            results[reader] = run_reader(reader, paths, args.repeat)
            print(f"{reader}: done", file=sys.stderr, flush=True)
        rows = ["| file | " + " | ".join(READERS) + " |", "|" + " --- |" * (len(READERS) + 1)]
        for name, path in files:
            rows.append(f"| {name} | " + " | ".join(_cell(results.get(r, {}).get(str(path))) for r in READERS) + " |")
        rows += ["", "| broken file | " + " | ".join(READERS) + " |", "|" + " --- |" * (len(READERS) + 1)]
        for what, path in bad:
            cells = []
            for reader in READERS:
                got = results.get(reader, {}).get(str(path))
                cells.append("-" if got is None else ("no error: " + _cell(got)) if "error" not in got else
                             got["error"].replace(str(folder) + os.sep, "").replace("|", "\\|"))
            rows.append(f"| {what} | " + " | ".join(cells) + " |")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    legend = ("Each cell: best load time, peak memory allocated (tracemalloc), triangles kept; N normals, "
              "T texture coordinates, C vertex colours kept.")
    (out / "mesh_readers.md").write_text(legend + "\n\n" + "\n".join(rows) + "\n")
    (out / "mesh_readers.json").write_text(json.dumps(results, indent=1))
    print(legend + "\n\n" + "\n".join(rows))


if __name__ == "__main__":
    main()
