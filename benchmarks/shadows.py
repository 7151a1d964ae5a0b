"""Cast shadows (issue 19): the cost of one shadowed light, bunny on a plane at 1920x1080.

    python benchmarks/shadows.py [--frames 10] [--size 1920 1080] [--threads 2] [--out benchmarks/results]

For each light (point, spot, directional, and an area light of 16 samples) the same scene is
rendered with the light's ``shadows`` off and on, alternately (paired frames in one process,
after warm-up frames), and the ratio reported: the median of the per-pair ratios (on / off)
and the ratio of the medians. Targets (reported, never asserted): at most 1.6x for a point,
spot or directional light, at most 4x for the area light. A frame is ``ombrage.render(scene)``
(the float frame); ``frame.image()`` is the same with or without shadows and is left out.
Writes results_shadows.md and results_shadows.json to --out, and the shadowed frames' PNGs
to --out/images.
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from cpuload import OtherLoad  # noqa: E402
from scenes import MESH_DIR  # noqa: E402

BUNNY = MESH_DIR / "stanford-bunny.obj"
TARGETS = {"point": 1.6, "spot": 1.6, "directional": 1.6, "area": 4.0}


def scene(kind: str, width: int, height: int, threads: int):
    """The bunny (fitted, largest side 1) standing on a 4 x 4 floor, one light of ``kind``
    (shadows off), an ambient light; Phong shading, Blinn-Phong reflection."""
    import ombrage
    from ombrage import primitives

    bunny = ombrage.load_scene(BUNNY).objects
    for obj in bunny:
        obj.material = ombrage.Material(ambient=(0.7, 0.55, 0.4), diffuse=(0.7, 0.55, 0.4), specular=(0.4,) * 3,
                                        shininess=32.0)
    lo = min(float((o.world_from_object()[:3, :3] @ o.mesh.positions.T).T[:, 1].min()
                   + o.world_from_object()[1, 3]) for o in bunny)
    for obj in bunny:
        obj.translate = (obj.translate[0], obj.translate[1] - lo, obj.translate[2])
    floor = ombrage.SceneObject(primitives.plane(4.0), ombrage.Material(diffuse=(0.6,) * 3, specular=(0.0,) * 3),
                                rotate=(-90.0, 0.0, 0.0), name="floor")
    light = {"point": ombrage.PointLight(position=(1.2, 2.2, 1.4)),
             "spot": ombrage.SpotLight(position=(1.2, 2.2, 1.4), direction=(-1.2, -1.9, -1.4), cutoff=35.0,
                                       exponent=4.0),
             "directional": ombrage.DirectionalLight(direction=(-0.5, -1.0, -0.6)),
             "area": ombrage.AreaLight(position=(1.2, 2.2, 1.4), u=(0.6, 0.0, 0.0), v=(0.0, 0.0, 0.6), samples=16),
             }[kind]
    camera = ombrage.Camera(position=(0.0, 1.1, 2.4), target=(0.0, 0.35, 0.0), fov_y=45.0)
    settings = ombrage.RenderSettings(width=width, height=height, shading="phong", reflection="blinn-phong",
                                      threads=threads)
    return ombrage.Scene([*bunny, floor], [ombrage.AmbientLight(intensity=0.15), light], camera, settings), light


def measure(kind: str, frames: int, width: int, height: int, threads: int, images: Path) -> dict:
    import ombrage

    sc, light = scene(kind, width, height, threads)
    first = {}
    for on in (False, True):                    # first frames (compilation from the cache) and warm-up
        light.shadows = on
        t0 = time.perf_counter()
        ombrage.render(sc)
        first[on] = time.perf_counter() - t0
        ombrage.render(sc)
    times = {False: [], True: []}
    with OtherLoad() as load:
        for k in range(frames):
            for on in ((False, True) if k % 2 == 0 else (True, False)):      # alternate who goes first
                light.shadows = on
                t0 = time.perf_counter()
                ombrage.render(sc)
                times[on].append(time.perf_counter() - t0)
    light.shadows = True
    ombrage.render(sc).save(images / f"shadows_bunny_{kind}_{width}x{height}_T{threads}.png")
    pairs = [b / a for a, b in zip(times[False], times[True])]
    off, on = statistics.median(times[False]), statistics.median(times[True])
    return {"light": kind, "size": [width, height], "threads": threads, "frames": frames,
            "off_ms": [t * 1e3 for t in times[False]], "on_ms": [t * 1e3 for t in times[True]],
            "median_off_ms": off * 1e3, "median_on_ms": on * 1e3, "ratio_of_medians": on / off,
            "median_pair_ratio": statistics.median(pairs), "target": TARGETS[kind],
            "first_frame_off_ms": first[False] * 1e3, "first_frame_on_ms": first[True] * 1e3,
            "other_load_percent": load.pct}


def table(rows: list, header: str) -> str:
    out = [header, "",
           "| light | size | threads | off ms | on ms | on / off (median of pairs) | ratio of medians | target | "
           "first frame on ms | other load % |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        w, h = r["size"]
        out.append(f"| {r['light']} | {w}x{h} | {r['threads']} | {r['median_off_ms']:.1f} | {r['median_on_ms']:.1f} | "
                   f"{r['median_pair_ratio']:.2f}x | {r['ratio_of_medians']:.2f}x | {r['target']:.1f}x | "
                   f"{r['first_frame_on_ms']:.0f} | {r['other_load_percent']:.0f} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--size", type=int, nargs=2, default=[1920, 1080])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--lights", nargs="+", default=list(TARGETS), choices=list(TARGETS))
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args(argv)
    if not BUNNY.is_file():
        print(f"mesh file missing: {BUNNY}", file=sys.stderr)
        return 1
    import numba
    import numpy

    import ombrage  # noqa: F401

    images = args.out / "images"
    images.mkdir(parents=True, exist_ok=True)
    rows = []
    for kind in args.lights:
        rows.append(measure(kind, args.frames, *args.size, args.threads, images))
        print(table(rows[-1:], "").strip().splitlines()[-1], flush=True)
    header = (f"# ombrage benchmarks: cast shadows (issue 19)\n\n{time.strftime('%Y-%m-%d %H:%M:%S')} | "
              f"{platform.processor() or platform.machine()} | Python {platform.python_version()} | "
              f"numba {numba.__version__} | numpy {numpy.__version__}\n\n"
              f"Bunny (fitted) on a 4 x 4 floor, Phong / Blinn-Phong, one light (+ ambient) with shadows off and "
              f"on, {args.frames} pairs of frames after warm-up, alternating; ratios from the same run. "
              f"Other load: CPU time other processes used while the frames were timed, % of all CPUs.")
    (args.out / "results_shadows.md").write_text(table(rows, header), encoding="utf-8")
    (args.out / "results_shadows.json").write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
