"""Frames per second of ``ombrage animate``: in this process, on a local Dask cluster
(``--workers 2``), and on a two-worker cluster started by hand (``dask scheduler`` and two
``dask worker`` processes on 127.0.0.1); and the per-frame cost of going through Dask on
small frames. Numbers for docs/animation.md (reported, never asserted).

    python3 benchmarks/animation.py                    # about 3 minutes on a quiet 2-core machine
    python3 benchmarks/animation.py --frames 40        # shorter

The animation: the Stanford bunny (../shared/data/meshes, beside the repository), 640x480,
Phong shading, an orbit of 360 degrees and a light moving, 120 frames, written as PNG
frames (as ``ombrage animate -o DIR/``: rendered, encoded, written atomically with the
manifest). Each mode writes into a fresh folder. "steady" is the rate between the 20th
frame and the last (the start-up left out: processes, numba's cache, the mesh parsed by
each worker); "wall" the whole job, start-up included (for the clusters: the cluster
started, the job run, the cluster stopped).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
BUNNY = REPO.parent / "shared" / "data" / "meshes" / "stanford-bunny.obj"
RESULTS = REPO / "benchmarks" / "results"

SCENE = """
[render]
width = {width}
height = {height}
shading = "phong"

[camera]
position = [0.0, 0.15, 1.9]
target = [0.0, 0.0, 0.0]
fov_y = 35.0

[[lights]]
type = "ambient"
intensity = 0.15

[[lights]]
type = "point"
position = [2.0, 2.0, 3.0]

[[objects]]
{object}
[objects.material]
diffuse = [0.7, 0.6, 0.5]
specular = 0.4
shininess = 40.0

[animation]
frames = {frames}

[[animation.tracks]]
key = "lights[1].position[1]"
frames = [0, {last}]
values = [2.0, -1.0]

[animation.orbit]
degrees = 360.0
"""


def write_scene(folder: Path, name: str, frames: int, width: int, height: int, obj: str) -> Path:
    path = folder / f"{name}.toml"
    path.write_text(SCENE.format(width=width, height=height, object=obj, frames=frames, last=frames - 1))
    return path


def _cpu() -> float:
    import resource

    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def timed_run(path: Path, out: Path, scheduler: str | None = None, workers: int | None = None,
              threads: int | None = None) -> dict:
    """One job into ``out``: wall times, the rate, and the CPU seconds a frame costs each
    process (this one: the client; the workers; the scheduler): on a machine shared with
    other work, the CPU times are what stays true."""
    from ombrage import animation, jobs
    from ombrage.jobs.cluster import connect, local_threads, run_on_cluster
    from ombrage.jobs.writer import FolderWriter

    start = time.perf_counter()
    stamps = []
    anim = animation.load(path)
    job = jobs.animation_job(anim, 0, anim.frames)

    def done(task):
        stamps.append(time.perf_counter() - start)

    cpu = {}
    if scheduler is None and workers is None:
        before = _cpu()
        jobs.run(job, out, done=done, threads=threads)
        cpu["client"] = _cpu() - before
        setup = 0.0
    else:
        with connect(scheduler, workers) as client:
            setup = time.perf_counter() - start
            marks = [(_cpu(), sum(client.run(_cpu).values()), client.run_on_scheduler(_cpu))]
            with FolderWriter(out) as writer:
                run_on_cluster(job, writer.pending(job.tasks), writer.write, client,
                               threads or (local_threads(workers) if workers else None), done)
            marks.append((_cpu(), sum(client.run(_cpu).values()), client.run_on_scheduler(_cpu)))
        cpu = {name: b - a for name, a, b in zip(("client", "workers", "scheduler"), *marks)}
    wall = time.perf_counter() - start
    n = len(stamps)
    skip = min(20, n // 4)
    steady = (n - 1 - skip) / (stamps[-1] - stamps[skip]) if n - 1 > skip else float("nan")
    result = {"frames": n, "wall_s": round(wall, 3), "setup_s": round(setup, 3), "fps_wall": round(n / wall, 2),
              "fps_steady": round(steady, 2), "first_frame_s": round(stamps[0] - setup, 3),
              "ms_per_frame_steady": round(1000 / steady, 2)}
    result.update({f"cpu_ms_per_frame_{name}": round(1000 * v / n, 2) for name, v in cpu.items()})
    return result


class HandCluster:
    """``dask scheduler`` and N ``dask worker --nthreads 1`` processes on 127.0.0.1."""

    def __init__(self, folder: Path, workers: int, threads: int = 1) -> None:
        env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
        file = folder / "scheduler.json"
        dask = [sys.executable, "-m", "dask"]
        quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        self.processes = [subprocess.Popen(dask + ["scheduler", "--host", "127.0.0.1", "--port", "0",
                                                   "--no-dashboard", "--scheduler-file", str(file)], **quiet)]
        while True:                                   # the file once it is there and whole
            try:
                self.address = json.loads(file.read_text())["address"]
                break
            except (OSError, ValueError, KeyError):
                time.sleep(0.05)
        self.processes += [subprocess.Popen(dask + ["worker", self.address, "--nthreads", "1", "--no-dashboard",
                                                    "--host", "127.0.0.1"], **quiet) for _ in range(workers)]
        from distributed import Client

        with Client(self.address, timeout=60) as client:
            client.wait_for_workers(workers, timeout=120)

    def close(self) -> None:
        for p in self.processes:
            p.terminate()
        for p in self.processes:
            p.wait(timeout=30)


def in_process_costs(path: Path, frames: int = 20) -> dict:
    """ms per frame in this process: the whole image (the frame's scene, render, PNG bytes),
    the render alone, and the write (atomic, manifest, fsync); the mesh's parse."""
    from ombrage import animation, jobs
    from ombrage.io.scene_file import load_scene
    from ombrage.jobs.render import image_bytes
    from ombrage.jobs.tasks import apply_changes
    from ombrage.jobs.writer import FolderWriter
    from ombrage.renderer import render

    anim = animation.load(path)
    job = jobs.animation_job(anim, 0, min(frames, anim.frames))
    scene = job.scenes[job.tasks[0].scene]
    image_bytes(scene, job.tasks[0], job.output)                      # warm
    whole = alone = write = 0.0
    sizes = []
    with tempfile.TemporaryDirectory() as scratch, FolderWriter(Path(scratch) / "f") as writer:
        writer.pending(job.tasks)
        for task in job.tasks:
            a = time.perf_counter()
            data = image_bytes(scene, task, job.output)
            b = time.perf_counter()
            writer.write(task, data)
            c = time.perf_counter()
            still = apply_changes(scene, task.changes)
            d = time.perf_counter()
            render(still)
            e = time.perf_counter()
            whole, write, alone = whole + b - a, write + c - b, alone + e - d
            sizes.append(len(data))
    n = len(job.tasks)
    start = time.perf_counter()
    load_scene(path)
    return {"image_ms": round(1000 * whole / n, 2), "render_ms": round(1000 * alone / n, 2),
            "write_ms": round(1000 * write / n, 2), "png_bytes": int(sum(sizes) / n),
            "load_scene_ms": round(1000 * (time.perf_counter() - start), 1),
            "shipped_bytes": sum(os.path.getsize(p) for p in job.paths.values())}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--small-frames", type=int, default=200)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    if not BUNNY.is_file():
        print(f"the bunny is not there: {BUNNY}", file=sys.stderr)
        return 1
    import numba

    results = {"cores": os.cpu_count(), "numba_threads": numba.config.NUMBA_NUM_THREADS, "frames": args.frames}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        bunny = write_scene(tmp, "bunny", args.frames, 640, 480, f'mesh = "{BUNNY.as_posix()}"\nfit = true')
        small = write_scene(tmp, "small", args.small_frames, 32, 24, 'primitive = "sphere"\nsegments = 12\nrings = 6')
        timed_run(small, tmp / "warm")                             # the numba cache, here
        results["bunny_costs_in_process"] = in_process_costs(bunny)
        modes = {"in_process": {}, "workers_2": {"workers": 2}}
        for name, where in modes.items():
            results[f"bunny_{name}"] = timed_run(bunny, tmp / f"b_{name}", **where)
            print(name, results[f"bunny_{name}"], flush=True)
        for name, workers in (("cluster_2", 2), ("cluster_1", 1)):
            cluster = HandCluster(tmp, workers)
            try:
                if workers == 2:
                    results[f"bunny_{name}"] = timed_run(bunny, tmp / f"b_{name}", scheduler=cluster.address)
                    print(name, results[f"bunny_{name}"], flush=True)
                results[f"small_{name}"] = timed_run(small, tmp / f"s_{name}", scheduler=cluster.address)
                print("small", name, results[f"small_{name}"], flush=True)
            finally:
                cluster.close()
            (tmp / "scheduler.json").unlink(missing_ok=True)
        results["small_in_process_1_thread"] = timed_run(small, tmp / "s_here_1", threads=1)
        results["small_in_process"] = timed_run(small, tmp / "s_here")
        print("small here", results["small_in_process_1_thread"], results["small_in_process"], flush=True)
        overhead = results["small_cluster_1"]["ms_per_frame_steady"] - \
            results["small_in_process_1_thread"]["ms_per_frame_steady"]
        results["dask_overhead_ms_per_frame"] = round(overhead, 2)
        one = results["small_cluster_1"]
        cpu = sum(one[f"cpu_ms_per_frame_{k}"] for k in ("client", "workers", "scheduler"))
        results["dask_overhead_cpu_ms_per_frame"] = round(cpu - results["small_in_process_1_thread"]
                                                          ["cpu_ms_per_frame_client"], 2)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "animation.json").write_text(json.dumps(results, indent=2) + "\n")
    print(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
