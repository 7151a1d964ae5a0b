"""Property-based fuzzing of the command line (issue #7).

Random scenes (valid, invalid, and syntactically broken; TOML and JSON) and random meshes
(OBJ, PLY ascii and binary, OFF, STL; valid, out-of-range, non-finite, truncated) go
through ``ombrage render``; the contract is always the same:

* status 0: the image (and every AOV) exists, has the size asked for, and no NaN;
  stderr holds only ``warning: ...`` lines;
* status 2: stderr is ``warning:`` lines then exactly one ``error: ...`` line, no
  traceback; the previous output is untouched and no file is left behind.

Anything else (a traceback, status 1 = an internal error, a NaN pixel) is a bug.
``OMBRAGE_FUZZ_EXAMPLES=N`` runs N examples per test instead of the default (a long session).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import struct
import sys
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

try:
    import ombrage  # noqa: F401
except ImportError:  # not installed: use the source tree
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ombrage.cli import main  # noqa: E402
from ombrage.io.scene_file import PRIMITIVE_KEYS  # noqa: E402

EXAMPLES = int(os.environ.get("OMBRAGE_FUZZ_EXAMPLES", "0")) or None
FUZZ = settings(max_examples=EXAMPLES or 80, deadline=None, derandomize=EXAMPLES is None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much])

# ---------------------------------------------------------------- values

SPECIAL_FLOATS = [0.0, -0.0, 1.0, -1.0, 0.5, 90.0, 180.0, 1e-300, -1e-300, 1e300, -1e300, 1e30, 1e31,
                  float("nan"), float("inf"), float("-inf"), 5e-324, 1.7976931348623157e308]
wild_number = st.one_of(
    st.sampled_from(SPECIAL_FLOATS),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.integers(-3, 3), st.sampled_from([2**31, 2**63, -2**63, 10**30, 10**400]),
)
text = st.text(st.characters(blacklist_categories=("Cs",)), max_size=6)
wild = st.one_of(wild_number, st.booleans(), text, st.none(),
                 st.lists(wild_number, max_size=4))
small = st.floats(-3, 3, allow_nan=False, width=32)
positive = st.floats(0.0625, 4, allow_nan=False, width=32)
unit = st.floats(0, 1, allow_nan=False, width=32)


def one_in(n):
    """True about once in n draws (a middle value: hypothesis favours the ends of ranges)."""
    return st.integers(0, n - 1).map(lambda k: k == n // 2)


def maybe(valid, invalid=wild, n=25):
    """Mostly ``valid``, once in ``n`` a wild value of any type."""
    return one_in(n).flatmap(lambda rare: invalid if rare else valid)


def rarely(valid, *invalid, n=12):
    """``valid``, or once in ``n`` one of the given (invalid) values."""
    return one_in(n).flatmap(lambda rare: st.sampled_from(invalid) if rare else valid)


def vec3(x=small):
    return st.lists(x, min_size=3, max_size=3)


def table(fields: dict, extra_keys=("widht", "colour", "cutof", "zzz")):
    """A dict with a random subset of ``fields`` (name -> strategy), rarely an unknown key."""
    names = sorted(fields)

    @st.composite
    def build(draw):
        out = {}
        for name in draw(st.lists(st.sampled_from(names), unique=True, max_size=len(names))):
            out[name] = draw(maybe(fields[name]))
        if draw(one_in(30)):
            out[draw(st.sampled_from(extra_keys))] = draw(wild)
        return out
    return build()


RENDER = {
    "width": rarely(st.integers(1, 24), 0, -1, 10**9, 2**40),       # never a valid huge size
    "height": rarely(st.integers(1, 24), 0, -5, 10**9),
    "shading": rarely(st.sampled_from(["flat", "gouraud", "phong"]), "toon"),
    "reflection": rarely(st.sampled_from(["lambert", "phong", "blinn-phong"]), "metal"),
    "background": rarely(vec3(unit), [0, -1, 0], [1e31, 0, 0]),
    "encoding": rarely(st.sampled_from(["linear", "srgb"]), "gamma"),
    "cull_backfaces": st.booleans(), "two_sided": st.booleans(), "perspective_correct": st.booleans(),
    "threads": rarely(st.integers(1, 3), 0), "samples": rarely(st.sampled_from([1, 4, 9, 16]), 2, 0),
}
CAMERA = {
    "projection": rarely(st.sampled_from(["perspective", "orthographic"]), "fisheye"),
    "position": rarely(vec3(), [0, 0, 1e300], [1e-200, 0, 0]), "target": vec3(),
    "up": rarely(vec3(), [0, 0, 0], [0, 1e-200, 0]),
    "fov_y": rarely(st.floats(1, 179, allow_nan=False), 0, 180, -10, 1e-300, 179.99999999),
    "height": rarely(positive, 0, -1), "near": rarely(st.floats(0.001, 1, allow_nan=False), 0, -1, 1e-300),
    "far": rarely(st.floats(1.5, 50, allow_nan=False), 0.5, 1e300),
}
LIGHT_COMMON = {"color": rarely(vec3(unit), [1, -1, 1], [1e20, 1, 1]),
                "intensity": rarely(st.floats(0, 3, allow_nan=False), -1, 1e20, 0)}
LIGHTS = {
    "ambient": {},
    "point": {"position": vec3(), "attenuation": rarely(vec3(unit), [0, 0, 0], [0, 0, 1]), "direction": vec3(),
              "exponent": positive},
    "directional": {"direction": rarely(vec3(), [0, 0, 0])},
    "spot": {"position": vec3(), "direction": rarely(vec3(), [0, 0, 0]),
             "cutoff": rarely(st.floats(0, 90, allow_nan=False), 0.0, 90.0, -1, 95),
             "exponent": rarely(positive, 0, 1e300, -1), "attenuation": vec3(unit)},
    "area": {"position": vec3(), "u": vec3(), "v": vec3(), "radius": rarely(positive, 0, -1),
             "samples": rarely(st.integers(1, 6), 0, 5000), "attenuation": vec3(unit)},
}
TEXTURES = st.one_of(rarely(st.just("tex.png"), "corrupt.png", "missing.png", "mesh.obj", n=4),
                     st.fixed_dictionaries({"checker": rarely(st.integers(1, 9), 0)}),
                     st.fixed_dictionaries({"uv_grid": rarely(st.integers(1, 9), 0)}),
                     st.fixed_dictionaries({"checker": st.integers(1, 4), "colors": st.lists(vec3(unit),
                                                                                             max_size=3)}))
MATERIAL = {
    "ambient": vec3(unit) | unit, "diffuse": rarely(vec3(unit) | unit, [0.5, -0.1, 0.5]),
    "specular": vec3(unit) | unit, "emission": rarely(vec3(unit) | unit, 1e31, [2, 2, 2]),
    "shininess": rarely(st.floats(0, 200, allow_nan=False) | st.just(0.0), -1, 1e300),
    "opacity": rarely(unit, 2, -0.5), "texture": TEXTURES, "specular_map": TEXTURES, "emission_map": TEXTURES,
    "opacity_map": TEXTURES,
    "texture_filter": rarely(st.sampled_from(["nearest", "bilinear", "trilinear"]), "cubic"),
    "texture_wrap": rarely(st.sampled_from(["repeat", "clamp", "mirror"]), "wrap"),
}
PRIMITIVE_PARAMS = {"radius": rarely(positive, 0), "segments": rarely(st.integers(3, 12), 2, 2000),
                    "rings": rarely(st.integers(2, 8), 1), "size": rarely(positive, -1),
                    "subdivisions": rarely(st.integers(0, 2), -1, 9), "divisions": rarely(st.integers(1, 4), 0),
                    "height": positive, "major": positive, "minor": positive}
OBJECT = {"fit": st.booleans(), "translate": vec3(), "rotate": vec3(st.floats(-360, 360, allow_nan=False)),
          "scale": rarely(positive | vec3(positive), 0, [1, 0, 1], 1e300), "name": text,
          "material": table(MATERIAL)}


@st.composite
def lights(draw):
    kind = draw(st.sampled_from(sorted(LIGHTS)))
    light = draw(table({**LIGHT_COMMON, **LIGHTS[kind]}))
    if not draw(one_in(25)):
        light["type"] = kind
    else:
        light["type"] = draw(st.sampled_from(["laser", "spott", 3]))
    return light


@st.composite
def objects(draw):
    obj = draw(table(OBJECT))
    which = draw(st.integers(0, 9))
    if which < 6:
        obj["primitive"] = draw(rarely(st.sampled_from(["sphere", "icosphere", "plane", "cube", "cylinder",
                                                        "torus"]), "spher"))
        params = sorted(PRIMITIVE_KEYS.get(obj["primitive"], PRIMITIVE_PARAMS))
        if draw(one_in(20)):                    # a parameter of another primitive
            params = sorted(PRIMITIVE_PARAMS)
        for key in draw(st.lists(st.sampled_from(params), unique=True, max_size=2)) if params else []:
            obj[key] = draw(PRIMITIVE_PARAMS.get(key, positive))
    elif which < 9:
        obj["mesh"] = draw(rarely(st.sampled_from(["mesh.obj", "mesh.ply"]), "missing.obj", "tex.png", n=6))
    return obj


@st.composite
def documents(draw):
    doc = {}
    if draw(st.booleans()):
        doc["render"] = draw(table(RENDER))
    if draw(st.booleans()):
        doc["camera"] = draw(table(CAMERA))
    if draw(st.integers(0, 3)):
        doc["lights"] = draw(st.lists(lights(), max_size=3))
    doc["objects"] = draw(st.lists(objects(), max_size=3))
    if draw(one_in(30)):
        doc[draw(st.sampled_from(["light", "object", "rendr"]))] = draw(wild)
    if draw(one_in(30)):                        # a value of the wrong type for a whole table
        doc[draw(st.sampled_from(["render", "camera", "lights", "objects"]))] = draw(wild)
    return doc


# ---------------------------------------------------------------- serialisation

def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return toml_string(v)
    if v is None:
        return '""'                                         # TOML has no null
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_string(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_document(doc: dict) -> str:
    return "".join(f"{toml_string(k)} = {toml_value(v)}\n" for k, v in doc.items())


def toml_string(text: str) -> str:
    """A TOML basic string (JSON's escapes would split astral characters into surrogates)."""
    def escape(c):
        return f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else "\\" + c if c in '"\\' else c
    return '"' + "".join(escape(c) for c in text) + '"'


@st.composite
def scene_files(draw):
    """(file name, bytes): TOML or JSON, sometimes with a byte edited (syntax errors)."""
    doc = draw(documents())
    name = draw(st.sampled_from(["scene.toml", "scene.toml", "scene.json"]))
    text = (toml_document(doc) if name.endswith(".toml") else json.dumps(doc)).encode()
    if draw(one_in(7)) and text:
        at = draw(st.integers(0, len(text) - 1))
        text = text[:at] + draw(st.sampled_from([b"", b"=", b"[", b"}", b'"', b"\n", b"\xff", b"#"])) + \
            text[at + draw(st.integers(0, 2)):]
    return name, text


# ---------------------------------------------------------------- meshes

mesh_float = st.one_of(st.floats(-2, 2, allow_nan=False, width=32),
                       st.sampled_from([0.0, 1e30, -1e38, 1e308, float("nan"), float("inf")]))


@st.composite
def meshes(draw):
    """(extension, bytes) of a random mesh: mostly valid, sometimes broken in one of many ways."""
    weird = draw(one_in(4))
    n = draw(st.integers(0 if weird else 3, 8))
    coord = mesh_float if weird else st.floats(-2, 2, allow_nan=False, width=32)
    verts = draw(st.lists(st.lists(coord, min_size=3, max_size=3), min_size=n, max_size=n))
    lo, hi = (-n - 2, n + 2) if weird else (0, max(n - 1, 0))
    faces = draw(st.lists(st.lists(st.integers(lo, hi), min_size=2 if weird else 3, max_size=5), max_size=10))
    if not weird:
        faces = [f for f in faces if n and len(f) >= 3]
    ext = draw(st.sampled_from([".obj", ".ply-ascii", ".ply-binary", ".off", ".stl"]))
    if ext == ".obj":
        text = "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in verts)
        if draw(st.booleans()):
            text += "vn 0 0 1\nvn 0 0 0\nvt 0 0\nvt 1 1\n"
            def face(f):
                return " ".join(f"{i + 1 if i >= 0 else i}/{1 + k % 2}/{1 + k % 2}" for k, i in enumerate(f))
        else:
            def face(f):
                return " ".join(str(i + 1 if i >= 0 else i) for i in f)
        data = (text + "".join(f"f {face(f)}\n" for f in faces)).encode()
    elif ext == ".off":
        data = (f"OFF\n{n} {len(faces)} 0\n" + "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in verts)
                + "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces)).encode()
    elif ext.startswith(".ply"):
        fmt = "ascii" if ext == ".ply-ascii" else "binary_little_endian"
        head = (f"ply\nformat {fmt} 1.0\nelement vertex {n}\nproperty float x\nproperty float y\n"
                f"property float z\nelement face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
        if fmt == "ascii":
            body = "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in verts) + \
                "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces)
            data = (head + body).encode()
        else:
            with np.errstate(over="ignore"):                # 1e308 -> inf in float32: wanted
                data = head.encode() + b"".join(struct.pack("<3f", *np.float32(v)) for v in verts) + \
                    b"".join(struct.pack("<B", len(f)) + struct.pack(f"<{len(f)}i", *f) for f in faces)
        ext = ".ply"
    else:
        tris = [[verts[i] for i in f[:3]] for f in faces if len(f) >= 3 and all(0 <= i < n for i in f[:3])]
        with np.errstate(over="ignore"):
            data = b"\0" * 80 + struct.pack("<I", len(tris)) + b"".join(
                struct.pack("<12fH", 0, 0, 1, *np.float32([c for v in t for c in v]), 0) for t in tris)
    if draw(one_in(9)) and data:                             # truncated
        data = data[: draw(st.integers(0, len(data) - 1))]
    return ext, data


# ---------------------------------------------------------------- the contract

def check_contract(folder: Path, source: Path, flags=(), aovs=(), suffix=".npy"):
    out = folder / "out" / f"o{suffix}"
    out.parent.mkdir(exist_ok=True)
    out.write_bytes(b"precious")
    before = sorted(out.parent.iterdir())
    argv = ["render", str(source), "-o", str(out), *flags]
    if aovs:
        argv += ["--aov", ",".join(aovs)]
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()) as stdout:
        status = main(argv)
    err = err.getvalue()
    lines = err.splitlines()
    assert "Traceback" not in err and stdout.getvalue() == "", err
    assert status in (0, 2), f"status {status}: {err}"
    if status == 0:
        assert all(line.startswith("warning: ") for line in lines), err
        if suffix == ".png":                       # a PNG has no NaN to look for: it must decode
            from PIL import Image
            for path in [out] + [out.with_name(f"o.{name}.png") for name in aovs]:
                with Image.open(path) as image:
                    image.load()
            return "ok"
        img = np.load(out)
        assert img.ndim == 3 and img.shape[2] in (3, 4)
        assert np.all(np.isfinite(img)), "NaN or infinite pixels"
        for name in aovs:
            aov = np.load(out.with_name(f"o.{name}.npy"))
            assert aov.shape[:2] == img.shape[:2]
            assert not np.any(np.isnan(aov)), f"NaN in the {name} AOV"
            if name != "depth":
                assert np.all(np.isfinite(aov)), f"non-finite {name} AOV"
        return "ok"
    assert lines and lines[-1].startswith("error: "), err
    assert all(line.startswith("warning: ") for line in lines[:-1]), err
    assert out.read_bytes() == b"precious"
    assert sorted(out.parent.iterdir()) == before, "a file was left behind"
    return lines[-1]


def outcome(result: str) -> str:
    """A coarse label of a result, for --hypothesis-show-statistics: "ok" or the kind of error."""
    if result == "ok":
        return "rendered"
    what = result.split(": ")[-1]
    return "error: " + re.sub(r"-?\d[\d.e+-]*|'[^']*'|\[[^]]*\]|\([^)]*\)", "_", what)[:60]


def write_assets(folder: Path, mesh=None):
    from PIL import Image
    Image.new("RGB", (4, 4), (200, 100, 50)).save(folder / "tex.png")
    (folder / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    ext, data = mesh or (".obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    (folder / "mesh.obj").write_bytes(data if ext == ".obj" else b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (folder / "mesh.ply").write_bytes(data if ext == ".ply" else
                                      b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                      b"property float y\nproperty float z\nelement face 1\n"
                                      b"property list uchar int vertex_indices\nend_header\n"
                                      b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")


AOV_CHOICES = st.lists(st.sampled_from(["depth", "normal", "emission", "ambient", "diffuse", "specular"]),
                       unique=True, max_size=3)


OUTPUTS = st.sampled_from([(".npy", []), (".npy", []), (".npy", ["--alpha"]), (".png", []),
                           (".png", ["--bits", "16"]), (".png", ["--alpha", "--bits", "16"])])


@FUZZ
@given(scene=scene_files(), mesh=meshes(), aovs=AOV_CHOICES, output=OUTPUTS)
def test_random_scenes_render_or_fail_with_one_line(scene, mesh, aovs, output):
    name, text = scene
    suffix, flags = output
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        write_assets(folder, mesh)
        source = folder / name
        source.write_bytes(text)
        event(outcome(check_contract(folder, source, flags, aovs=aovs, suffix=suffix)))


SIZE_FLAGS = st.lists(st.sampled_from([["--width", "16"], ["--height", "9"], ["--shading", "flat"],
                                       ["--shading", "gouraud"], ["--samples", "4"], ["--threads", "1"],
                                       ["--encoding", "srgb"], ["--reflection", "phong"]]), max_size=3)


@FUZZ
@given(mesh=meshes(), flags=SIZE_FLAGS, aovs=AOV_CHOICES)
def test_random_meshes_render_or_fail_with_one_line(mesh, flags, aovs):
    ext, data = mesh
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        source = folder / f"fuzz{ext}"
        source.write_bytes(data)
        event(outcome(check_contract(folder, source, ["--width", "20", "--height", "14"]
                                     + [a for f in flags for a in f], aovs)))
