"""ombrage benchmark suite: steady-state frame time, first frame, import time, peak memory, and the
same scenes on OpenGL (Mesa llvmpipe) side by side with PSNR. See benchmarks/README.md.

    python benchmarks/run.py [--quick] [--group core|textures|transparency ...] [--out benchmarks/results]
                             [--frames 10] [--retries N] [--no-gl]

Groups (all by default; --group may be repeated): core (the mesh/size/shading/lights/threads matrix,
GL side by side, import time, cold cache, determinism) -> results.md/json; textures (issue 3:
texture filters and samples = 4 against the untextured single-sample frame) -> results_textures.md/json;
transparency (issue 4: ten interpenetrating transparent spheres, halos, against the opaque frame)
-> results_transparency.md/json.

Every measurement runs in a fresh child process (worker.py; gl_worker.py for GL), so first-frame
latency, import time and peak memory (ru_maxrss of the child) are those of a new process.
Targets are reported, never asserted.
"""
from __future__ import annotations

import argparse
import hashlib
import importlib.metadata as md
import json
import math
import os
import platform
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from cpuload import OtherLoad  # noqa: E402
from scenes import CLUSTER, REPO, SPHERES, label, missing_mesh  # noqa: E402

SHADINGS = ("flat", "gouraud", "phong")
REFLECTIONS = ("lambert", "phong", "blinn-phong")
VGA, HD, UHD = [640, 480], [1920, 1080], [3840, 2160]
BASE = dict(mesh="bunny", size=HD, shading="phong", reflection="blinn-phong", lights=1, threads=2)
GL_PYTHONS = [os.environ.get("OMBRAGE_BENCH_GL_PYTHON", ""), "/tmp/glvenv/bin/python", sys.executable]
GROUPS = ("core", "textures", "transparency")
RESULT_STEMS = {"core": "results", "textures": "results_textures", "transparency": "results_transparency"}
# textures (issue 3): each mesh untextured, then each filter, and samples = 4, at 1920x1080
TEX_BASE = dict(group="textures", mesh="spot", size=HD, shading="phong", reflection="blinn-phong", threads=2,
                texture=None, samples=1)
TEX_MESHES = ("spot", "sphere-100k")
TEX_ROWS = ((None, 1), ("nearest", 1), ("bilinear", 1), ("trilinear", 1), (None, 4), ("trilinear", 4))
TEX_QUICK = ((None, 1), ("trilinear", 1), ("trilinear", 4))
# transparency (issue 4): the ten spheres opaque, transparent, as halos, with a light halo
TR_BASE = dict(group="transparency", mesh=CLUSTER, size=HD, shading="phong", reflection="blinn-phong", lights=1,
               threads=2, surface="opaque", light_halo=False, max_layers=8)
TR_ALL_LAYERS = 20  # each ray crosses at most 10 spheres twice: no pixel overflows 20 layers
OVERFLOW = re.compile(r"(\d+) pixels had more than max_layers")


def vary(**changes) -> dict:
    return {**BASE, **changes}


def dedupe(cfgs: list[dict]) -> list[dict]:
    seen, out = set(), []
    for cfg in cfgs:
        key = json.dumps(cfg, sort_keys=True)
        if key not in seen:
            seen.add(key)
            out.append(cfg)
    return out


def default_matrix() -> list[dict]:
    """Every axis varied one at a time from BASE, plus the side-by-side scenes (bunny, ogre)."""
    return dedupe([BASE]
                  + [vary(mesh=m) for m in ("ogre", *SPHERES)]
                  + [vary(size=s) for s in (VGA, UHD)]
                  + [vary(shading=s, reflection=r) for s in SHADINGS for r in REFLECTIONS]
                  + [vary(lights=8), vary(threads=1)]
                  + [vary(mesh=m, size=s, shading=sh) for m in ("bunny", "ogre") for s in (VGA, HD)
                     for sh in ("phong", "gouraud", "flat")])


def quick_matrix() -> list[dict]:
    return dedupe([BASE, vary(size=VGA), vary(shading="gouraud"), vary(shading="flat", reflection="lambert"),
                   vary(lights=8), vary(threads=1), vary(mesh="sphere-10k"), vary(mesh="sphere-100k")])


def texture_matrix(quick: bool) -> list[dict]:
    rows = TEX_QUICK if quick else TEX_ROWS
    return [dict(TEX_BASE, mesh=m, texture=t, samples=n) for m in TEX_MESHES for t, n in rows]


def transparency_matrix(quick: bool) -> list[dict]:
    """--quick: opaque and transparent only, at 640x480 (the transparent 1920x1080 frame takes seconds)."""
    if quick:
        return [dict(TR_BASE, size=VGA), dict(TR_BASE, size=VGA, surface="transparent")]
    return [TR_BASE, dict(TR_BASE, surface="transparent"), dict(TR_BASE, surface="halo"),
            dict(TR_BASE, light_halo=True), dict(TR_BASE, surface="transparent", max_layers=TR_ALL_LAYERS)]


def group_determinism(group: str) -> list[dict]:
    """threads 1 vs 2 for the groups, at 640x480."""
    if group == "textures":
        return [dict(TEX_BASE, mesh=m, size=VGA, texture="trilinear") for m in TEX_MESHES]
    return [dict(TR_BASE, size=VGA, surface="transparent"), dict(TR_BASE, size=VGA, surface="halo", light_halo=True)]


def available(cfgs):
    return [c for c in cfgs if missing_mesh(c["mesh"]) is None]


# ---------------------------------------------------------------- child processes

def child(cmd: list[str], env: dict | None = None, timeout: float = 1800) -> tuple[dict | None, str]:
    """Run a child; return (its RESULT json, "") or (None, why it failed)."""
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                           env={**os.environ, **(env or {})})
    except subprocess.TimeoutExpired:
        return None, f"timed out after {timeout:.0f} s"
    for line in reversed(p.stdout.splitlines()):
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):]), ""
    lines = [ln.strip() for ln in p.stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.split(":")[0].endswith(("Error", "Exception", "Interrupt"))]
    return None, f"exit status {p.returncode}: " + (errors[-1] if errors else " | ".join(lines[-3:]) or "no output")


def ombrage_child(task: str, args: dict, env: dict | None = None):
    return child([sys.executable, str(HERE / "worker.py"), task, json.dumps(args), repr(time.time())], env)


def find_gl() -> dict:
    """The interpreter with moderngl, and whether gl_available() holds there."""
    for python in dict.fromkeys(p for p in GL_PYTHONS if p):
        if not (Path(python).exists() or shutil.which(python)):
            continue
        if subprocess.run([python, "-c", "import moderngl"], capture_output=True).returncode:
            continue
        res, err = child([python, str(HERE / "gl_worker.py"), "check"], timeout=120)
        if res is None:
            return dict(ok=False, python=python, reason=f"GL check failed: {err}")
        return dict(python=python, **res)
    return dict(ok=False, python=None, reason="no interpreter with moderngl found (tried "
                + ", ".join(p for p in GL_PYTHONS if p) + "); install the 'bench' extra or /tmp/glvenv")


# ---------------------------------------------------------------- one row

def gl_skip_reason(cfg: dict, gl: dict) -> str | None:
    if cfg.get("group"):
        return f"the GL reference has no {cfg['group']}"
    if not gl["ok"]:
        return gl["reason"]
    if cfg["reflection"] == "phong":
        return "the GL reference implements Lambert and Blinn-Phong only, not Phong (R.V)"
    return None


def delivers(cfg: dict) -> str:
    """What an ombrage row's timed frame delivers: the core rows (side by side with OpenGL, whose
    frame ends with an 8-bit read-back) the 8-bit image in memory (render + Frame.image); the
    textures and transparency rows, compared with a reference row of their own, the float frame."""
    return "float" if cfg.get("group") else "8-bit"


def measure(cfg: dict, args, gl: dict, with_gl: bool, images: Path) -> dict:
    """One attempt at a row: the ombrage child, then the GL child and the image comparison."""
    row = {}
    slug = label(cfg).replace(" ", "_").replace("/", "-")
    image = str(images / f"{slug}.png") if cfg.get("group") else None  # the groups' first frames, to look at
    with tempfile.TemporaryDirectory(prefix="ombrage-bench-") as tmp:
        res, err = ombrage_child("frames", dict(cfg=cfg, frames=args.frames, warmup=args.warmup, deliver=delivers(cfg),
                                                export=tmp if with_gl else None, image=image))
        if res is None:
            return dict(error=err)
        row.update(res)
        if not with_gl:
            row["gl_skipped"] = gl_skip_reason(cfg, gl) or ("--no-gl" if not args.gl else "not in --quick")
            return row
        res, err = child([gl["python"], str(HERE / "gl_worker.py"), tmp, str(args.frames)],
                         env={"LP_NUM_THREADS": str(cfg["threads"])})
        if res is None:
            return dict(row, gl_error=err)
        row["gl"] = res
        row["ratio"] = row["median_ms"] / res["median_ms"]
        # in a child too, so that this process stays small: a child's ru_maxrss starts at its parent's
        res, err = ombrage_child("compare", dict(folder=tmp, images=str(images), slug=slug))
        row.update(res or dict(compare_error=err))
    return row


def wait_quiet(args) -> float | None:
    """With --wait-quiet S: wait (at most S seconds, in 1 s samples) until other processes use at most
    --max-load % of the machine. Returns the seconds waited (None: gave up, or waiting is off)."""
    if args.wait_quiet <= 0:
        return None
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < args.wait_quiet:
        with OtherLoad() as load:
            time.sleep(1.0)
        if load.pct <= args.max_load:
            return time.perf_counter() - t0
    return None


def run_row(cfg: dict, args, gl: dict, images: Path) -> dict:
    """A row; rerun (up to --retries times) while other processes disturbed it, keep the quietest.
    With --wait-quiet, each attempt first waits for the machine to be quiet."""
    row = dict(cfg=cfg, label=label(cfg), source=source_hash())
    if (why := missing_mesh(cfg["mesh"])) is not None:
        return dict(row, skipped=why)
    with_gl = args.gl and gl_skip_reason(cfg, gl) is None and (not args.quick or cfg["mesh"] == "bunny")
    attempts = []
    for _ in range(1 + args.retries):
        wait_quiet(args)
        attempts.append(measure(cfg, args, gl, with_gl, images))
        if "median_ms" not in attempts[-1] or other_load(attempts[-1]) <= args.max_load:
            break
    best = min(attempts, key=lambda a: other_load(a) if "median_ms" in a else math.inf)
    return dict(row, **best, attempts=len(attempts))


# ---------------------------------------------------------------- derived checks and targets

def find(rows, cfg):
    return next((r for r in rows if r["cfg"] == cfg and "median_ms" in r), None)


def ratio_check(rows, a, b, size_a, size_b) -> dict | None:
    """Cost of b relative to a, and per doubling of the size (triangles or pixels)."""
    ra, rb = find(rows, a), find(rows, b)
    if ra is None or rb is None:
        return None
    ratio = rb["median_ms"] / ra["median_ms"]
    doublings = math.log2(size_b(rb) / size_a(ra))
    return dict(a=ra["label"], b=rb["label"], size_factor=2 ** doublings, time_ratio=ratio,
                per_doubling=ratio ** (1 / doublings))


def derived(rows, extra) -> dict:
    faces = lambda r: r["faces"]  # noqa: E731
    pixels = lambda r: r["cfg"]["size"][0] * r["cfg"]["size"][1]  # noqa: E731
    spheres = [vary(mesh=m) for m in SPHERES]
    out = dict(
        triangle_scaling=[c for a, b in zip(spheres, spheres[1:]) if (c := ratio_check(rows, a, b, faces, faces))],
        pixel_scaling=[c for s, t in ((VGA, HD), (HD, UHD))
                       if (c := ratio_check(rows, vary(size=s), vary(size=t), pixels, pixels))])
    one, eight = find(rows, BASE), find(rows, vary(lights=8))
    if one and one.get("render_median_ms"):
        out["image_vs_float"] = one["median_ms"] / one["render_median_ms"]
    if one and eight:
        out["lights_8_vs_1"] = eight["median_ms"] / one["median_ms"]
    t1 = find(rows, vary(threads=1))
    if one and t1:
        out["threads_1_vs_2"] = t1["median_ms"] / one["median_ms"]
        out["threads_rows_identical"] = t1["color_sha256"] == one["color_sha256"]
    out.update(extra)
    ok_rows = [r for r in rows if "median_ms" in r]
    out["rows_with_jit_compiles"] = [r["label"] for r in ok_rows if r["jit_compiled"]]
    out["max_first_frame_ms"] = max((r["first_frame_ms"] for r in ok_rows), default=None)
    return out


def targets(rows, d) -> list[dict]:
    t = []

    def add(name, value, limit, unit="", aim=None):
        if value is not None:
            t.append(dict(target=name, value=value, limit=limit, unit=unit, ok=value <= limit, aim=aim))

    # issue 18, against the fair OpenGL reference, both sides delivering an 8-bit image in memory
    for mesh in ("bunny", "ogre"):
        for size in (VGA, HD):
            for shading, limit in (("phong", 0.5), ("gouraud", 0.6), ("flat", 0.6)):
                r = find(rows, vary(mesh=mesh, size=size, shading=shading))
                add(f"{label(vary(mesh=mesh, size=size, shading=shading))}: ombrage/llvmpipe", r and r.get("ratio"),
                    limit, "x")
    r = find(rows, vary(lights=8))
    add(f"{label(vary(lights=8))}: ombrage/llvmpipe", r and r.get("ratio"), 0.6, "x")
    add("8-bit image frame / float frame (baseline: render + Frame.image over render)", d.get("image_vs_float"),
        1.1, "x")
    r = find(rows, vary(mesh="sphere-1m"))
    add("sphere-1m 1920x1080 phong: ms/frame", r and r["median_ms"], 250, "ms")
    r = find(rows, vary(mesh="sphere-4m"))
    add("sphere-4m: peak memory (2 GB = 1907 MiB)", r and r["peak_rss_mib"], 2e9 / 2**20, "MiB")
    for c in d["triangle_scaling"] + d["pixel_scaling"]:
        add(f"{c['a']} -> {c['b']}: cost per doubling", c["per_doubling"], 2.1, "x")
    add("8 point lights / 1 light at 1920x1080", d.get("lights_8_vs_1"), 3.0, "x")
    add("import ombrage (median)", d.get("import_s"), 0.5, "s")
    r = find(rows, BASE)
    add("fresh process -> first frame done, warm cache (baseline)", r and r["to_first_frame_s"], 1.5, "s")
    cold = d.get("cold_cache") or {}
    add("fresh process -> first frame done, cold cache", cold.get("to_first_frame_s"), 20, "s")
    checks = d.get("determinism", [])
    if checks:
        differ = sum(not c["identical"] for c in checks)
        t.append(dict(target="threads 1 vs 2: bit-identical colour", value=f"{len(checks) - differ}/{len(checks)}",
                      limit="all", unit="", ok=differ == 0, aim=None))
    return t


# ---------------------------------------------------------------- report

def fmt(x, nd=1) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return f"{x:.{nd}f}" if isinstance(x, float) else str(x)


def other_load(row) -> float | None:
    """CPU other processes used during the timed frames (ombrage or GL, the larger), % of the machine."""
    loads = [x["other_cpu_pct"] for x in (row, row.get("gl", {})) if "other_cpu_pct" in x]
    return max(loads) if loads else None


def markdown(meta, rows, d, tgts) -> str:
    L = [f"# ombrage benchmarks ({meta['mode']})", "",
         f"{meta['date']} | {meta['cpu']} ({meta['cpus']} CPUs) | Python {meta['python']} | numba {meta['numba']} "
         f"| numpy {meta['numpy']} | GL: {meta['gl'].get('renderer') or meta['gl'].get('reason')}", "",
         DELIVERS_TEXT, "",
         f"Median of {meta['frames']} frames after {meta['warmup']} warm-up frames, first point light turned "
         "0.01 rad about Y each frame. Every row is a fresh process; first frame = the first `render` call and "
         "its `Frame.image` (warm numba cache); fresh->1st = process spawn to first frame done (import + scene "
         "load + render + image); image() ms: the `Frame.image` part of the median frame (median of the "
         "per-frame differences). Peak = ru_maxrss of the child. llvmpipe uses LP_NUM_THREADS = ombrage "
         "threads. PSNR: the two 8-bit RGB images of the first frame, whole image, peak 255; max diff: the "
         "largest difference of a channel, in 1/255. Other load: CPU time other processes used while the "
         "frames were timed, % of all CPUs.", "",
         "| scene | faces | size | shading | reflection | lights | threads | median ms | min ms | image() ms "
         "| first frame ms | fresh->1st s | peak MiB | llvmpipe ms | ombrage/llvmpipe | PSNR dB | max diff /255 "
         "| other load % |",
         "|" + "---|" * 18]
    notes = []
    for r in rows:
        c = r["cfg"]
        head = f"| {c['mesh']} | {fmt(r.get('faces'))} | {c['size'][0]}x{c['size'][1]} | {c['shading']} | " \
               f"{c['reflection']} | {c['lights']} | {c['threads']} |"
        if "median_ms" not in r:
            L.append(head + f" {'skipped: ' + r['skipped'] if 'skipped' in r else 'FAILED: ' + r['error']} |"
                     + " |" * 10)
            continue
        gl = r.get("gl", {})
        L.append(head + f" {fmt(r['median_ms'])} | {fmt(r['min_ms'])} | {fmt(r.get('image_median_ms'), 2)} | "
                 f"{fmt(r['first_frame_ms'])} | "
                 f"{fmt(r['to_first_frame_s'], 2)} | {fmt(r['peak_rss_mib'], 0)} | {fmt(gl.get('median_ms'))} | "
                 f"{fmt(r.get('ratio'), 2)} | {fmt(r.get('psnr_db'), 1)} | {fmt(r.get('max_abs_diff_255'))} | "
                 f"{fmt(other_load(r), 0)} |")
        if "gl_error" in r:
            notes.append(f"- {r['label']}: GL failed: {r['gl_error']}")
    gl_skips = sorted({r["gl_skipped"] for r in rows if "gl_skipped" in r})
    notes += run_notes(rows, meta)
    L += [""] + [f"- GL column empty where: {s}" for s in gl_skips] + notes
    L += ["", "## Derived checks", "", "| check | value |", "|---|---|"]
    for c in d["triangle_scaling"] + d["pixel_scaling"]:
        L.append(f"| {c['a']} -> {c['b']} ({c['size_factor']:.2f}x size) | {c['time_ratio']:.2f}x time, "
                 f"{c['per_doubling']:.2f}x per doubling |")
    for key, text in (("image_vs_float", "render + Frame.image / render alone (baseline, the same frames)"),
                      ("lights_8_vs_1", "8 lights / 1 light (baseline)"),
                      ("threads_1_vs_2", "1 thread / 2 threads (baseline)")):
        if key in d:
            L.append(f"| {text} | {d[key]:.2f}x |")
    if "threads_rows_identical" in d:
        L.append(f"| baseline T1 row vs T2 row, first frame sha256 equal | {d['threads_rows_identical']} |")
    for c in d.get("determinism", []):
        L.append(f"| threads 1 vs 2 array_equal: {c['label']} | {c['identical']}"
                 + ("" if c["identical"] else f" ({c['differing_pixels']} px, max diff {c['max_abs_diff']:.3g})")
                 + f"; 8-bit image: {c.get('image_identical')} |")
    if "determinism_error" in d:
        L.append(f"| threads 1 vs 2 array_equal | FAILED: {d['determinism_error']} |")
    if "import_s" in d:
        L.append(f"| import ombrage, median of {len(d['import_runs_s'])} fresh processes | {d['import_s']:.3f} s |")
    if (cold := d.get("cold_cache")):
        if "error" in cold:
            L.append(f"| cold cache first frame | FAILED: {cold['error']} |")
        else:
            L.append(f"| cold cache ({cold['label']}): spawn -> first frame | {cold['to_first_frame_s']:.1f} s "
                     f"(import {cold['import_s']:.2f} s, render {cold['first_frame_ms'] / 1e3:.1f} s, "
                     f"{len(cold['jit_compiled'])} kernels compiled) |")
    L += targets_table(tgts)
    return "\n".join(L) + "\n"


def targets_table(tgts) -> list[str]:
    L = ["", "## Targets (reported, not asserted)", "", "| target | value | limit | met |", "|---|---|---|---|"]
    for t in tgts:
        digits = {"ms": 1, "MiB": 0}.get(t["unit"], 2)
        v = t["value"] if isinstance(t["value"], str) else f"{t['value']:.{digits}f} {t['unit']}"
        aim = f" (aim {t['aim']})" if t["aim"] else ""
        limit = t["limit"] if isinstance(t["limit"], str) else f"{t['limit']:.4g}"
        L.append(f"| {t['target']} | {v} | {limit}{aim} | {'yes' if t['ok'] else '**no**'} |")
    return L


# ---------------------------------------------------------------- the textures and transparency groups

def reference_cfg(cfg: dict) -> dict:
    """The row a group row is compared with: untextured single-sample / the opaque spheres."""
    if cfg["group"] == "textures":
        return dict(cfg, texture=None, samples=1)
    return dict(cfg, surface="opaque", light_halo=False, max_layers=TR_BASE["max_layers"])


def uses_layers(cfg: dict) -> bool:
    return cfg["surface"] != "opaque" or cfg["light_halo"]


def slots_kib(cfg: dict) -> float:
    """The layer memory of one thread in kernels/layers.py: a TILE x TILE tile's sorted int64
    keys (K per pixel), fragment counts (int32) and opacity sums (int64), and one row's
    resolved and shaded fragments (face int32, bary 3 x float32, depth float32, colour and
    opacity 4 x float32)."""
    from ombrage.kernels.raster import TILE
    k = cfg["max_layers"]
    return (TILE * TILE * (k * 8 + 4 + 8) + TILE * k * (4 + 12 + 4 + 16)) / 2**10 if uses_layers(cfg) else 0.0


def overflow_pixels(row) -> int | None:
    """Pixels with more than max_layers transparent layers in the first frame (from ombrage's warning)."""
    hits = [int(m.group(1)) for w in row.get("warnings", []) if (m := OVERFLOW.search(w))]
    return hits[0] if hits else (0 if not row.get("warnings") else None)


def paired_sets(group: str, rows) -> list[list[dict]]:
    """[reference, variant] per variant row, for worker.py paired (not the 20-layer row: seconds a frame).
    One variant a process: with several, a variant rendered right after a supersampled frame paid
    its aftermath (about 4 ms at 1920x1080, caches refilled) in half the rounds, the reference never."""
    sets = {}
    for r in rows:
        c = r["cfg"]
        if "median_ms" in r and not (group == "transparency" and c["max_layers"] > TR_BASE["max_layers"]):
            sets.setdefault(json.dumps(reference_cfg(c), sort_keys=True), []).append(c)
    out = []
    for key, cfgs in sets.items():
        ref = json.loads(key)
        variants = [c for c in cfgs if c != ref]
        if any(c == ref for c in cfgs):
            out += [[ref, v] for v in variants]
    return out


def run_paired(group: str, rows, args, log) -> list[dict]:
    """Each reference and its variants in turn in one process, --frames rounds (ratios under the same load)."""
    out = []
    for cfgs in paired_sets(group, rows):
        wait_quiet(args)
        res, err = ombrage_child("paired", dict(cfgs=cfgs, rounds=args.frames, warmup=args.warmup))
        if res is None:
            out.append(dict(reference=label(cfgs[0]), error=err))
            log(f"paired {label(cfgs[0])}: FAILED: {err}")
            continue
        out.append(dict(reference=label(cfgs[0]), rounds=args.frames, other_cpu_pct=res["other_cpu_pct"],
                        peak_rss_mib=res["peak_rss_mib"],
                        rows=[dict(label=label(c), cfg=c, median_ms=m, ratio_median=q, ratio_min=lo, ratio_max=hi)
                              for c, m, q, lo, hi in zip(cfgs, res["median_ms"], res["ratio_median"],
                                                         res["ratio_min"], res["ratio_max"])][1:]))
        log(f"paired {label(cfgs[0])} ({res['other_cpu_pct']:.0f}% other load): "
            + ", ".join(f"{r['label'].split(' ', 2)[-1]} {r['ratio_median']:.2f}x" for r in out[-1]["rows"]))
    return out


def group_derived(group: str, rows, extra) -> dict:
    """Each row against its reference row: time ratio, and (transparency) the extra peak memory."""
    out = dict(relative=[])
    for r in rows:
        ref = find(rows, reference_cfg(r["cfg"])) if "median_ms" in r else None
        if ref is None:
            continue
        c = dict(label=r["label"], reference=ref["label"], time_ratio=r["median_ms"] / ref["median_ms"],
                 min_ratio=r["min_ms"] / ref["min_ms"])
        if group == "transparency":
            c.update(peak_extra_mib=r["peak_rss_mib"] - ref["peak_rss_mib"], slots_kib=slots_kib(r["cfg"]),
                     overflow_pixels=overflow_pixels(r))
        r["vs_reference"], r["vs_reference_min"] = c["time_ratio"], c["min_ratio"]
        out["relative"].append(c)
    out.update(extra)
    ok_rows = [r for r in rows if "median_ms" in r]
    out["rows_with_jit_compiles"] = [r["label"] for r in ok_rows if r["jit_compiled"]]
    return out


def group_targets(group: str, rows, d: dict | None = None) -> list[dict]:
    t = []
    paired = {p["label"]: p for s in (d or {}).get("paired", []) for p in s.get("rows", [])}

    def add(name, value, limit, unit="x"):
        if value is not None:
            t.append(dict(target=name, value=value, limit=limit, unit=unit, ok=value <= limit, aim=None))

    if group == "textures":  # issue 3: trilinear texturing adds under 30% to a Phong frame
        for r in rows:
            c = r["cfg"]
            if c["texture"] == "trilinear" and c["samples"] == 1 and "vs_reference" in r:
                add(f"{label(c)} / untextured S1", r["vs_reference"], 1.3)
                add(f"{label(c)} / untextured S1, paired in one process",
                    paired.get(label(c), {}).get("ratio_median"), 1.3)
    else:                    # issue 4: ten transparent spheres under 3x the opaque frame time
        for r in rows:
            c = r["cfg"]
            if (c["surface"] == "transparent" and not c["light_halo"] and c["max_layers"] == TR_BASE["max_layers"]
                    and "vs_reference" in r):
                add(f"{label(c)} / opaque", r["vs_reference"], 3.0)
                add(f"{label(c)} / opaque, paired in one process",
                    paired.get(label(c), {}).get("ratio_median"), 3.0)
    return t


DELIVERS_TEXT = ("**What both sides deliver**: an 8-bit RGB image in memory. ombrage: `render` then "
                 "`Frame.image()`, (H, W, 3) uint8 (linear, what an 8-bit PNG of the frame holds), timed together. "
                 "llvmpipe (OpenGL 3.3 core, moderngl, headless EGL): an RGBA8 colour and a 24-bit depth "
                 "renderbuffer, one program per shading and light count (the count compiled in), static geometry "
                 "uploaded once (untimed); the timed frame is uniforms, clear, draw, `glFinish` and the 8-bit "
                 "`glReadPixels` (RGBA, GL_UNSIGNED_BYTE) into a preallocated numpy array, rows top first "
                 "(flipped projection), alpha 1.")
FAULTS_TEXT = ("faults/frame: minor page faults per timed frame (memory the allocator took fresh from the "
               "kernel): glibc hands big per-frame buffers back to the kernel unless an earlier large free raised "
               "its mmap threshold (loading a texture does), so the same frame can cost more in one process than "
               "in another; the paired ratios below share one process.")
GROUP_TEXT = {
    "textures": "Issue 3. `spot`: examples/spot.toml as it is (its camera, ambient + point + directional "
                "light, material with p_a = 1, the 1024x1024 spot texture, repeat), only the size, `samples` "
                "and the texture filter changed. `sphere-100k`: the suite's material and lights, framed, with the "
                "same texture (repeat) over its uvs. `tex=none`: the same material without the texture. "
                "x ref = median ms / median ms of the untextured, single-sample row of the same mesh; x ref min: "
                "the same with min ms (less sensitive to other processes on a shared machine). "
                "Coverage: pixels with alpha > 0. " + FAULTS_TEXT,
    "transparency": "Issue 4. Ten UV spheres of radius 0.25 and 10,000 triangles each (100,000 in all), centres on a "
                    "Fibonacci sphere so that every two are at most one radius apart, the suite's material; `opaque` "
                    "opacity 1, `transparent` opacity 0.4, `halo` Halo(color=(1, 0.8, 0.3), density=2) (opacity 1); "
                    "`+light-halo`: LightHalo(radius=0.3, intensity=0.5) on the point light, which is in view. K (K8 "
                    "in the labels) = max_layers. x ref = median ms / median ms of the opaque row; x ref min: the "
                    "same with min ms (less sensitive to other processes on a shared machine). Peak = ru_maxrss of "
                    "the whole child; +peak = peak minus the opaque row's peak; slots = the layer memory of one "
                    "thread (kernels/layers.py composites tile by tile: a 64 x 64 tile's sorted int64 keys, K per "
                    "pixel, its fragment counts and opacity sums, and one row's resolved and shaded fragments; "
                    "no frame-sized array per layer); over K = pixels with more "
                    "than max_layers layers in the first frame (ombrage's warning: the farthest are merged into the "
                    "last). Coverage: pixels with alpha > 0. " + FAULTS_TEXT,
}


def run_notes(rows, meta) -> list[str]:
    """The notes every table gets: rows whose first frame compiled kernels, sources that changed
    during the run, rows measured while other processes were busy."""
    notes = [f"- {r['label']}: first frame includes numba compiling {', '.join(r['jit_compiled'])} "
             "(cache not warm: was the source edited during the run?)" for r in rows if r.get("jit_compiled")]
    versions = list(dict.fromkeys(r["source"] for r in rows if "source" in r))
    if len(versions) > 1:
        notes.append(f"- src/ombrage changed during the run: rows measured {len(versions)} versions "
                     f"({', '.join(versions)}; see `source` in the JSON)")
    busy = [r["label"] for r in rows if (other_load(r) or 0) > meta["max_load"]]
    if busy:
        notes.append(f"- {len(busy)} rows ran while other processes used more than {meta['max_load']:.0f}% of the "
                     f"machine (column 'other load'), even after {meta['retries']} reruns: their times are noisy")
    return notes


def group_markdown(group: str, meta, rows, d, tgts) -> str:
    L = [f"# ombrage benchmarks: {group} ({meta['mode']})", "",
         f"{meta['date']} | {meta['cpu']} ({meta['cpus']} CPUs) | Python {meta['python']} | numba {meta['numba']} "
         f"| numpy {meta['numpy']}", "",
         f"Median of {meta['frames']} frames after {meta['warmup']} warm-up frames, first point light turned "
         "0.01 rad about Y each frame; every row is a fresh process; first frame = the first `render` call "
         "(warm numba cache); fresh->1st = process spawn to first frame done. Other load: CPU time other "
         "processes used while the frames were timed, % of all CPUs. First frames: `images/` (PNG). "
         "**Delivered**: the float frame (`render`'s linear float32 colour, not converted to 8 bits; every row "
         "and its reference alike; the core group times the 8-bit image). " + GROUP_TEXT[group], ""]
    if group == "textures":
        L += ["| scene | faces | size | texture | samples | median ms | min ms | x ref | x ref min | first frame ms "
              "| fresh->1st s | peak MiB | faults/frame | coverage % | other load % |", "|" + "---|" * 15]
    else:
        L += ["| scene | faces | size | surfaces | light halo | K | median ms | min ms | x ref | x ref min "
              "| first frame ms | fresh->1st s | peak MiB | +peak MiB | slots KiB/thread | over K px | faults/frame "
              "| coverage % | other load % |", "|" + "---|" * 19]
    refs = {c["label"]: c for c in d["relative"]}
    for r in rows:
        c = r["cfg"]
        head = f"| {c['mesh']} | {fmt(r.get('faces'))} | {c['size'][0]}x{c['size'][1]} |"
        head += (f" {c['texture'] or 'none'} | {c['samples']} |" if group == "textures" else
                 f" {c['surface']} | {'yes' if c['light_halo'] else 'no'} | {c['max_layers']} |")
        if "median_ms" not in r:
            L.append(head + f" {'skipped: ' + r['skipped'] if 'skipped' in r else 'FAILED: ' + r['error']} |"
                     + " |" * (9 if group == "textures" else 12))
            continue
        line = head + (f" {fmt(r['median_ms'])} | {fmt(r['min_ms'])} | {fmt(r.get('vs_reference'), 2)} | "
                       f"{fmt(r.get('vs_reference_min'), 2)} | "
                       f"{fmt(r['first_frame_ms'])} | {fmt(r['to_first_frame_s'], 2)} | {fmt(r['peak_rss_mib'], 0)} |")
        if group == "transparency":
            rel = refs.get(r["label"], {})
            line += (f" {fmt(rel.get('peak_extra_mib'), 0)} | {fmt(slots_kib(c), 0)} | "
                     f"{fmt(overflow_pixels(r))} |")
        L.append(line + f" {fmt(r.get('minflt_per_frame'), 0)} | {fmt(100 * r['coverage'], 1)} | "
                 f"{fmt(other_load(r), 0)} |")
    notes = [f"- {r['label']}: ombrage warned: {w}" for r in rows for w in r.get("warnings", [])]
    L += [""] + notes + run_notes(rows, meta)
    if d.get("paired"):
        L += ["", "## Paired: reference and variants in turn, in one process", "",
              f"Each set ({d['paired'][0].get('rounds', '?')} rounds) renders its reference and one variant one after "
              "the other in a process of its own, the order reversed every round; ratio = median over the rounds of "
              "variant ms / reference ms of that round (min and max beside it), so that both share the load of "
              "the moment.", "",
              "| row | reference | ratio | min | max | median ms (paired) | other load % |", "|" + "---|" * 7]
        for s in d["paired"]:
            if "error" in s:
                L.append(f"| - | {s['reference']} | FAILED: {s['error']} | | | | |")
            for p in s.get("rows", []):
                L.append(f"| {p['label']} | {s['reference']} | {p['ratio_median']:.2f} | {p['ratio_min']:.2f} | "
                         f"{p['ratio_max']:.2f} | {p['median_ms']:.1f} | {s['other_cpu_pct']:.0f} |")
    checks = d.get("determinism", [])
    if checks or "determinism_error" in d:
        L += ["", "## threads 1 vs 2", "", "| check | value |", "|---|---|"]
    for c in checks:
        L.append(f"| array_equal: {c['label']} | {c['identical']}"
                 + ("" if c["identical"] else f" ({c['differing_pixels']} px, max diff {c['max_abs_diff']:.3g})")
                 + " |")
    if "determinism_error" in d:
        L.append(f"| array_equal | FAILED: {d['determinism_error']} |")
    L += targets_table(tgts)
    return "\n".join(L) + "\n"


def source_hash() -> str:
    """sha256 (12 hex) of src/ombrage/**/*.py: which version of the renderer a row measured."""
    h = hashlib.sha256()
    for f in sorted((REPO / "src" / "ombrage").rglob("*.py")):
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


def metadata(args, gl) -> dict:
    cpu = next((ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                if ln.startswith("model name")), platform.processor()) if Path("/proc/cpuinfo").exists() else ""
    return dict(mode="quick" if args.quick else "default", date=time.strftime("%Y-%m-%d %H:%M:%S"), cpu=cpu,
                cpus=os.cpu_count(), python=platform.python_version(), numba=md.version("numba"),
                numpy=md.version("numpy"), ombrage=md.version("ombrage"),
                frames=args.frames, warmup=args.warmup,
                retries=args.retries, max_load=args.max_load, wait_quiet=args.wait_quiet, gl=gl)


def jsonable(x):
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, list):
        return [jsonable(v) for v in x]
    return x


def run_matrix(matrix: list[dict], args, gl: dict, state: dict, log) -> list[dict]:
    rows = []
    for i, cfg in enumerate(matrix, 1):
        if state["warmed"] != (version := source_hash()):  # (re)fill the numba cache: first frames are warm-cache ones
            res, err = ombrage_child("warm", dict(groups=args.groups))
            log(f"numba cache warmed for source {version}" if res else f"cache warm-up failed: {err}",
                f"({len(res['jit_compiled'])} kernels compiled)" if res else "")
            state["warmed"] = version
        row = run_row(cfg, args, gl, args.out / "images")
        rows.append(row)
        status = row.get("skipped") or row.get("error") or (
            f"{row['median_ms']:.1f} ms, first {row['first_frame_ms']:.0f} ms, peak {row['peak_rss_mib']:.0f} MiB"
            + (f", llvmpipe {row['gl']['median_ms']:.1f} ms, ratio {row['ratio']:.2f}, PSNR {row['psnr_db']:.1f} dB"
               if "gl" in row else "")
            + (f", other load {other_load(row):.0f}%" if cfg.get("group") else ""))
        log(f"[{i}/{len(matrix)}] {row['label']}: {status}")
    return rows


def check_determinism(cfgs: list[dict], extra: dict, log) -> None:
    res, err = ombrage_child("determinism", dict(cfgs=available(cfgs)))
    extra["determinism"] = res["checks"] if res else []
    if res is None:
        extra["determinism_error"] = err
    log("threads 1 vs 2:", err or ", ".join(f"{c['label']}: {'identical' if c['identical'] else 'DIFFERENT'}"
                                           for c in res["checks"]))


def write_results(args, stem: str, meta, rows, d, tgts, text: str, log) -> None:
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"{stem}.json").write_text(json.dumps(jsonable(dict(meta=meta, rows=rows, checks=d, targets=tgts)),
                                                      indent=1))
    (args.out / f"{stem}.md").write_text(text)
    log("\n" + text)
    log(f"wrote {args.out / (stem + '.md')} and {args.out / (stem + '.json')} in {meta['elapsed_s']:.0f} s")


def run_core(args, state: dict, log) -> None:
    started = time.perf_counter()
    gl = find_gl() if args.gl else dict(ok=False, reason="--no-gl")
    log("GL reference:", gl.get("renderer") or f"SKIPPED ({gl['reason']})")
    for name in ("bunny", "ogre"):
        if (why := missing_mesh(name)) is not None:
            log(f"SKIPPING {name} rows: {why}")

    extra = {}
    runs = [r["import_s"] for _ in range(3 if args.quick else 7) if (r := ombrage_child("import", {})[0])]
    if runs:
        extra.update(import_s=statistics.median(runs), import_runs_s=runs)
        log(f"import ombrage: median {extra['import_s']:.3f} s over {len(runs)} processes")

    rows = run_matrix(quick_matrix() if args.quick else default_matrix(), args, gl, state, log)

    cold_cfg = next(iter(available([BASE, vary(mesh="sphere-100k")])))
    with tempfile.TemporaryDirectory(prefix="ombrage-cold-cache-") as cache:
        res, err = ombrage_child("cold", dict(cfg=cold_cfg, deliver=delivers(cold_cfg)), env={"NUMBA_CACHE_DIR": cache})
    extra["cold_cache"] = dict(label=label(cold_cfg), **res) if res else dict(label=label(cold_cfg), error=err)
    log("cold cache:", f"{res['to_first_frame_s']:.1f} s to first frame" if res else err)

    size = VGA if args.quick else HD
    det = [vary(size=size, shading=s) for s in SHADINGS] + [vary(size=size, mesh="sphere-100k")]
    if not args.quick:
        det += [vary(reflection="lambert"), vary(reflection="phong"), vary(lights=8), vary(mesh="ogre"),
                vary(mesh="sphere-1m")]
    check_determinism(det, extra, log)

    d = derived(rows, extra)
    tgts = targets(rows, d)
    meta = dict(metadata(args, gl), group="core", delivers=DELIVERS_TEXT)
    meta["elapsed_s"] = time.perf_counter() - started
    write_results(args, RESULT_STEMS["core"], meta, rows, d, tgts, markdown(meta, rows, d, tgts), log)


def run_group(group: str, args, state: dict, log) -> None:
    """The textures or the transparency group: rows, threads 1 vs 2, ratios to the reference rows."""
    started = time.perf_counter()
    gl = dict(ok=False, reason=f"the GL reference has no {group}")
    if (why := missing_mesh("spot")) is not None and group == "textures":
        log(f"SKIPPING spot rows: {why}")
    rows = run_matrix(texture_matrix(args.quick) if group == "textures" else transparency_matrix(args.quick),
                      args, gl, state, log)
    extra = {}
    if not args.quick:
        extra["paired"] = run_paired(group, rows, args, log)
    check_determinism(group_determinism(group), extra, log)
    d = group_derived(group, rows, extra)
    tgts = group_targets(group, rows, d)
    meta = dict(metadata(args, gl), group=group, delivers="the float frame (render alone), every row and its reference")
    meta["elapsed_s"] = time.perf_counter() - started
    write_results(args, RESULT_STEMS[group], meta, rows, d, tgts, group_markdown(group, meta, rows, d, tgts), log)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="a subset of every group that runs in a few minutes")
    ap.add_argument("--group", dest="groups", action="append", choices=GROUPS,
                    help="run this group only (repeat for several; default: all of them)")
    ap.add_argument("--out", type=Path, default=HERE / "results", help="folder for results*.md / results*.json")
    ap.add_argument("--frames", type=int, default=10, help="timed frames per row (at least 10)")
    ap.add_argument("--warmup", type=int, default=2, help="untimed frames after the first one")
    ap.add_argument("--no-gl", dest="gl", action="store_false", help="skip the OpenGL side by side")
    ap.add_argument("--retries", type=int, default=None,
                    help="reruns of a row disturbed by other processes (default 1; 0 with --quick)")
    ap.add_argument("--max-load", type=float, default=10.0,
                    help="other processes' CPU use (%% of the machine) above which a row is rerun")
    ap.add_argument("--wait-quiet", type=float, default=0.0, metavar="S",
                    help="before each attempt, wait up to S seconds for other load <= --max-load (default 0: off)")
    args = ap.parse_args()
    args.groups = [g for g in GROUPS if g in (args.groups or GROUPS)]
    args.frames = max(args.frames, 10)
    args.retries = (0 if args.quick else 1) if args.retries is None else args.retries
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # so children are killed and temp folders removed
    log = lambda *a: print(*a, flush=True)  # noqa: E731
    state = dict(warmed=None)  # the source version the numba cache was last warmed for
    for group in args.groups:
        log(f"== group {group}")
        if group == "core":
            run_core(args, state, log)
        else:
            run_group(group, args, state, log)


if __name__ == "__main__":
    main()
