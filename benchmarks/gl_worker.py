"""The OpenGL (llvmpipe) side of a row, in the interpreter that has moderngl (run by run.py).

    python gl_worker.py check            -> RESULT {"ok": bool, "reason": str, "renderer": str}
    python gl_worker.py FOLDER FRAMES    -> renders FOLDER/scene.{npz,json} (written by worker.py),
                                            saves FOLDER/gl.npy (the first frame, (H, W, 4) uint8),
                                            times FRAMES frames (draw, finish, 8-bit read-back)

LP_NUM_THREADS is set by run.py to ombrage's thread count. Does not import ombrage.
"""
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent / "gl"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from cpuload import OtherLoad  # noqa: E402
from gl_reference import GLRenderer, gl_available, time_frames  # noqa: E402


def check() -> dict:
    ok, reason = gl_available()
    name = ""
    if ok:
        with GLRenderer(8, 8) as r:
            name = r.renderer_name
    return dict(ok=ok, reason=reason, renderer=name)


def run(folder: Path, frames: int) -> dict:
    params = json.loads((folder / "scene.json").read_text())
    data = np.load(folder / "scene.npz")
    w, h = params.pop("width"), params.pop("height")
    scene = dict(positions=data["positions"], normals=data["normals"], faces=data["faces"],
                 clip_from_world=np.array(params.pop("clip_from_world")), **params)
    t = time.perf_counter()
    with GLRenderer(w, h) as renderer:
        image = renderer.render(**scene)   # first frame: context, shader JIT, upload
        first_ms = (time.perf_counter() - t) * 1e3
        np.save(folder / "gl.npy", image)
        with OtherLoad() as load:
            times = time_frames(renderer, frames=frames, **scene)
        name = renderer.renderer_name
    return dict(median_ms=statistics.median(times), min_ms=min(times), times_ms=times,
                first_frame_ms=first_ms, renderer=name, other_cpu_pct=load.pct,
                delivers="(H, W, 4) uint8: RGBA8 renderbuffer, glReadPixels RGBA/UNSIGNED_BYTE")


if __name__ == "__main__":
    out = check() if sys.argv[1] == "check" else run(Path(sys.argv[1]), int(sys.argv[2]))
    print("RESULT " + json.dumps(out), flush=True)
