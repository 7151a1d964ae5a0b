"""Peak memory and time of `ombrage render` of a 64x48 frame textured by one N x N PNG
(issue 16: a 9000x9000 PNG of 236 KB cost 55-75 bytes a texel and 17 s).

    python3 benchmarks/texture_memory.py [N] [FILTER]     # defaults: 9000 trilinear

Prints one JSON line: the PNG's size on disk, the peak resident memory beyond a warm-up
render (/proc/self/status VmHWM after clear_refs, in a fresh process), per texel, and the
seconds of the render (loading the scene included). Linux only. Writes in a temporary folder.
"""
import gc
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

from ombrage import cli

SCENE = ('[render]\nwidth = 64\nheight = 48\n[[objects]]\nprimitive = "sphere"\n[objects.material]\n'
         'texture_filter = "{filter}"\ntexture = "{image}"\n')


def status(key: str) -> int:
    return next(int(line.split()[1]) * 1024 for line in open("/proc/self/status") if line.startswith(key))


def main(n: int, filter_: str) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        y, x = np.mgrid[0:n, 0:n]
        rgb = np.stack([(x // 64 % 2) * 255, (y // 64 % 2) * 255, np.full_like(x, 128)], -1).astype(np.uint8)
        Image.fromarray(rgb).save(folder / "big.png")
        del y, x, rgb
        Image.new("RGB", (16, 16), (200, 100, 50)).save(folder / "small.png")
        (folder / "warm.toml").write_text(SCENE.format(filter=filter_, image="small.png"))
        (folder / "s.toml").write_text(SCENE.format(filter=filter_, image="big.png"))
        assert cli.main(["render", str(folder / "warm.toml"), "-o", str(folder / "warm.png")]) == 0
        gc.collect()
        with open("/proc/self/clear_refs", "w") as fh:      # the peak (VmHWM) starts again from here
            fh.write("5")
        before, start = status("VmRSS:"), time.perf_counter()
        assert cli.main(["render", str(folder / "s.toml"), "-o", str(folder / "out.png")]) == 0
        seconds, peak = time.perf_counter() - start, status("VmHWM:") - before
        return {"n": n, "filter": filter_, "png_bytes": (folder / "big.png").stat().st_size, "peak_bytes": peak,
                "bytes_per_texel": round(peak / n / n, 2), "seconds": round(seconds, 2)}


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 9000,
                          sys.argv[2] if len(sys.argv) > 2 else "trilinear")))
