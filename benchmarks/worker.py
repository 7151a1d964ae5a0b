"""One measurement in a fresh process (run by run.py with the ombrage interpreter).

    python worker.py TASK JSON_ARGS SPAWN_TIME

Tasks: ``frames`` (first frame, steady state, peak memory; optionally exports the scene and
the first image for the GL reference, or saves the first image as a PNG), ``import``, ``cold``
(first frame; run.py points NUMBA_CACHE_DIR to an empty folder), ``determinism`` (threads 1 vs 2),
``paired`` (a reference and its variants in turn, in one process), ``warm`` (fills the numba cache).
Prints one line ``RESULT {json}`` on stdout.
"""
import time

T0 = time.perf_counter()  # before any import below

import hashlib  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cpuload import OtherLoad  # noqa: E402


def rss_mib() -> float:
    """Peak resident memory of this process, MiB (ru_maxrss; Linux gives KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def hwm_mib() -> float | None:
    """The same from /proc/self/status VmHWM (not inherited from the parent, unlike ru_maxrss)."""
    try:
        line = next(ln for ln in open("/proc/self/status") if ln.startswith("VmHWM:"))
        return int(line.split()[1]) / 1024
    except (OSError, StopIteration, ValueError):
        return None


def jit_compiled() -> list[str]:
    """Kernels numba compiled in this process (cache misses) so far: [] means the cache was warm."""
    import importlib
    import pkgutil

    import ombrage.kernels
    names = []
    for info in pkgutil.iter_modules(ombrage.kernels.__path__):
        module = importlib.import_module(f"ombrage.kernels.{info.name}")
        for key, obj in vars(module).items():
            stats = getattr(obj, "stats", None)
            if getattr(obj, "__module__", None) == module.__name__ and hasattr(stats, "cache_misses"):
                names += [f"{info.name}.{key}"] * sum(stats.cache_misses.values())
    return names


def import_ombrage() -> float:
    t = time.perf_counter()
    import ombrage  # noqa: F401
    return time.perf_counter() - t


def deliver(frame, cfg: dict, what: str):
    """What a timed frame delivers: "8-bit", the (H, W, 3) uint8 image in memory (``Frame.image``,
    as the OpenGL side's 8-bit read-back), or "float", the frame as render returns it."""
    return frame.image(threads=cfg["threads"]) if what == "8-bit" else frame


def first_frame(cfg: dict, spawn: float, what: str = "float") -> tuple:
    """Import, build the scene, render once (and deliver ``what``): (scene, frame, image, timings)."""
    import_s = import_ombrage()
    from scenes import build_scene

    import ombrage
    t = time.perf_counter()
    scene = build_scene(cfg)
    setup_s = time.perf_counter() - t
    setup_rss = rss_mib()
    with warnings.catch_warnings(record=True) as caught:  # e.g. more than max_layers transparent layers
        warnings.simplefilter("always")
        t = time.perf_counter()
        frame = ombrage.render(scene, threads=cfg["threads"])
        image = deliver(frame, cfg, what)
        first_ms = (time.perf_counter() - t) * 1e3
    info = dict(delivers=what, import_s=import_s, setup_s=setup_s, first_frame_ms=first_ms,
                to_first_frame_s=time.time() - spawn, in_process_s=time.perf_counter() - T0,
                jit_compiled=jit_compiled(), setup_rss_mib=setup_rss,
                faces=int(sum(len(o.mesh.faces) for o in scene.objects)),
                coverage=float((frame.color[..., 3] > 0).mean()),
                warnings=list(dict.fromkeys(str(w.message) for w in caught)),
                color_sha256=hashlib.sha256(frame.color.tobytes()).hexdigest())
    return scene, frame, image, info


def task_frames(args: dict, spawn: float) -> dict:
    cfg, what = args["cfg"], args.get("deliver", "float")
    scene, frame, image, out = first_frame(cfg, spawn, what)  # first: it times `import ombrage`
    import numpy as np
    from scenes import gl_inputs, rotate_first_light

    import ombrage
    if args.get("export"):
        folder = Path(args["export"])
        arrays, params = gl_inputs(scene)
        np.savez(folder / "scene.npz", **arrays)
        (folder / "scene.json").write_text(json.dumps(params))
        np.save(folder / "ombrage.npy", frame.image(threads=cfg["threads"]))   # 8-bit, as GL's
    if args.get("image"):
        Path(args["image"]).parent.mkdir(parents=True, exist_ok=True)
        frame.save(args["image"])
    del frame, image
    warnings.simplefilter("ignore")  # the first frame recorded them; the frames below give the same
    for _ in range(args["warmup"]):
        rotate_first_light(scene)
        deliver(ombrage.render(scene, threads=cfg["threads"]), cfg, what)
    times, render_times = [], []
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    with OtherLoad() as load:
        for _ in range(args["frames"]):
            rotate_first_light(scene)
            t = time.perf_counter()
            frame = ombrage.render(scene, threads=cfg["threads"])
            rendered = time.perf_counter()
            deliver(frame, cfg, what)
            times.append((time.perf_counter() - t) * 1e3)
            render_times.append((rendered - t) * 1e3)
    out["other_cpu_pct"] = load.pct
    # the same frames split: render (the float frame) and, when delivering 8 bits, Frame.image
    out.update(render_median_ms=statistics.median(render_times),
               image_median_ms=statistics.median([a - b for a, b in zip(times, render_times)]))
    # minor page faults per timed frame: buffers the allocator got fresh from the kernel (zeroed pages)
    out["minflt_per_frame"] = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults) / args["frames"]
    out.update(median_ms=statistics.median(times), min_ms=min(times), max_ms=max(times), times_ms=times,
               peak_rss_mib=rss_mib(), vm_hwm_mib=hwm_mib())
    return out


def task_import(args: dict, spawn: float) -> dict:
    return dict(import_s=import_ombrage(), peak_rss_mib=rss_mib())


def task_cold(args: dict, spawn: float) -> dict:
    import os
    _, _, _, out = first_frame(args["cfg"], spawn, args.get("deliver", "float"))
    out.update(numba_cache_dir=os.environ.get("NUMBA_CACHE_DIR"), peak_rss_mib=rss_mib())
    return out


def task_compare(args: dict, spawn: float) -> dict:
    """ombrage.npy (H, W, 3) vs gl.npy (H, W, 4) uint8, the two 8-bit images delivered: PSNR (peak
    255, whole image, RGB), the largest difference and the share of pixels differing by more
    than 1 (in 1/255); PNGs of both and of |diff| x 8."""
    import math

    import numpy as np
    from PIL import Image
    folder, images = Path(args["folder"]), Path(args["images"])
    ours, gl = np.load(folder / "ombrage.npy"), np.load(folder / "gl.npy")[..., :3]
    d = np.abs(ours.astype(np.int32) - gl.astype(np.int32))
    mse = float(np.mean((d / 255.0) ** 2))
    images.mkdir(parents=True, exist_ok=True)
    for name, img in (("ombrage", ours), ("llvmpipe", gl), ("diff-x8", np.minimum(8 * d, 255).astype(np.uint8))):
        Image.fromarray(img).save(images / f"{args['slug']}-{name}.png")
    return dict(psnr_db=10 * math.log10(1 / mse) if mse > 0 else math.inf, max_abs_diff_255=int(d.max()),
                pixels_over_1_255=float(np.mean(d.max(axis=2) > 1)))


def task_determinism(args: dict, spawn: float) -> dict:
    import numpy as np
    from scenes import build_scene, label

    import ombrage
    warnings.simplefilter("ignore")
    checks = []
    for cfg in args["cfgs"]:
        scene = build_scene(cfg)
        one, two = (ombrage.render(scene, threads=t) for t in (1, 2))
        diff = np.abs(one.color.astype(np.float64) - two.color)
        checks.append(dict(cfg=cfg, label=label(cfg), identical=bool(np.array_equal(one.color, two.color)),
                           depth_identical=bool(np.array_equal(one.depth, two.depth)),
                           image_identical=bool(np.array_equal(one.image(threads=1), two.image(threads=2))),
                           max_abs_diff=float(diff.max()), differing_pixels=int(np.any(diff > 0, axis=2).sum())))
    return dict(checks=checks)


def task_paired(args: dict, spawn: float) -> dict:
    """cfgs[0] (the reference) and the others rendered in turn, ``rounds`` times, in this one process:
    the ratios of one round share the load of that moment, so their median resists other processes
    better than two fresh processes measured minutes apart. The order alternates every round."""
    from scenes import build_scene, rotate_first_light

    import ombrage
    warnings.simplefilter("ignore")
    cfgs = args["cfgs"]
    scenes = [build_scene(c) for c in cfgs]
    for scene, cfg in zip(scenes, cfgs):
        for _ in range(1 + args["warmup"]):
            rotate_first_light(scene)
            ombrage.render(scene, threads=cfg["threads"])
    times = [[] for _ in cfgs]
    order = list(range(len(cfgs)))
    with OtherLoad() as load:
        for _ in range(args["rounds"]):
            for k in order:
                rotate_first_light(scenes[k])
                t = time.perf_counter()
                ombrage.render(scenes[k], threads=cfgs[k]["threads"])
                times[k].append((time.perf_counter() - t) * 1e3)
            order.reverse()
    ratios = [[t / r for t, r in zip(ts, times[0])] for ts in times]
    return dict(times_ms=times, median_ms=[statistics.median(t) for t in times],
                ratio_median=[statistics.median(r) for r in ratios], ratio_min=[min(r) for r in ratios],
                ratio_max=[max(r) for r in ratios], other_cpu_pct=load.pct, peak_rss_mib=rss_mib())


def task_warm(args: dict, spawn: float) -> dict:
    """Render a small scene in every mode so every kernel is in the numba cache (and, for the
    textures and transparency groups, every filter, supersampling, layers, halos)."""
    from scenes import CLUSTER, build_scene, missing_mesh

    import ombrage
    warnings.simplefilter("ignore")
    groups = args.get("groups", ["core"])
    for shading in ("flat", "gouraud", "phong"):
        for reflection in ("lambert", "phong", "blinn-phong"):
            for lights in (1, 8):
                for threads in (1, 2):
                    cfg = dict(mesh="sphere-10k", size=[64, 48], shading=shading, reflection=reflection,
                               lights=lights, threads=threads)
                    ombrage.render(build_scene(cfg), threads=threads).image(threads=threads)
    small = dict(size=[64, 48], shading="phong", reflection="blinn-phong", threads=2)
    if "textures" in groups:
        for mesh in [m for m in ("spot", "sphere-10k") if missing_mesh(m) is None]:
            for texture, samples in ((None, 1), ("nearest", 1), ("bilinear", 1), ("trilinear", 1), ("trilinear", 4)):
                cfg = dict(small, group="textures", mesh=mesh, texture=texture, samples=samples)
                ombrage.render(build_scene(cfg), threads=2)
    if "transparency" in groups:
        for surface, light_halo in (("opaque", False), ("transparent", False), ("halo", False), ("opaque", True)):
            cfg = dict(small, group="transparency", mesh=CLUSTER, lights=1, surface=surface, light_halo=light_halo,
                       max_layers=8)
            ombrage.render(build_scene(cfg), threads=2)
    return dict(jit_compiled=jit_compiled())


TASKS = {"frames": task_frames, "compare": task_compare, "import": task_import, "cold": task_cold,
         "determinism": task_determinism, "paired": task_paired, "warm": task_warm}

if __name__ == "__main__":
    task, args, spawn = sys.argv[1], json.loads(sys.argv[2]), float(sys.argv[3])
    result = TASKS[task](args, spawn)
    print("RESULT " + json.dumps(result), flush=True)
