"""Profile ombrage's numba kernels with Linux ``perf``: names for the compiled code.

    python benchmarks/perf_map.py [--mesh bunny] [--size 1920 1080] [--shading phong]
                                  [--lights 1] [--threads 1] [--seconds 12]

perf cannot name code that numba compiled at run time: its samples show bare addresses.
This script renders a benchmark scene (benchmarks/scenes.py) with a fresh numba cache (so
that numba keeps each kernel's object code), writes ``/tmp/perf-PID.map`` (the file perf
reads for code made at run time: address, size and name of every function in those
objects, the helpers that LLVM did not inline included), then renders the scene in a
loop for ``--seconds``. While it loops, in another shell:

    perf record -F 1999 -p PID -o /tmp/perf.data -- sleep 6
    perf report -i /tmp/perf.data --no-children --sort sym

The object files and an index of their functions are left in /tmp/ombrage-perf/ for
``objdump -d`` (per-instruction costs: ``perf script -F ip`` against those addresses).
Needs ``pyelftools`` (``pip install pyelftools``); compiling every kernel takes about 20 s.
docs/performance.md says what was found with it.
"""
from __future__ import annotations

import argparse
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
OUT = Path("/tmp/ombrage-perf")


def _functions(cres) -> list:
    """(address, size, name) of the functions in one compiled kernel's object code."""
    from elftools.elf.elffile import ELFFile

    main = cres.fndesc.llvm_func_name
    base = cres.library.get_pointer_to_function(main)
    elf = ELFFile(io.BytesIO(cres.library._get_compiled_object()))     # kept only when just compiled
    symbols = [(s.name, s["st_value"], s["st_size"]) for s in elf.get_section_by_name(".symtab").iter_symbols()
               if s["st_info"]["type"] == "STT_FUNC" and s["st_shndx"] != "SHN_UNDEF"]
    start = next(value for name, value, _ in symbols if name == main)
    return [(base - start + value, max(size, 1), name) for name, value, size in symbols]


def write_map() -> int:
    """Writes /tmp/perf-PID.map for every compiled ombrage dispatcher; returns the count."""
    from numba.core.registry import CPUDispatcher

    OUT.mkdir(exist_ok=True)
    rows, index, seen = [], [], set()
    for module in [m for name, m in sys.modules.items() if name.startswith("ombrage")]:
        for obj in vars(module).values():
            if not isinstance(obj, CPUDispatcher) or id(obj) in seen:
                continue
            seen.add(id(obj))
            for n, cres in enumerate(obj.overloads.values()):
                try:
                    functions = _functions(cres)
                except (RuntimeError, StopIteration):      # loaded from a cache: no object code
                    continue
                path = OUT / f"{obj.__name__}-{n}.o"
                path.write_bytes(cres.library._get_compiled_object())
                rows += functions
                index += [(address, size, str(path), name) for address, size, name in functions]
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as f:
        for address, size, name in sorted(rows):
            f.write(f"{address:x} {size:x} {name.split('B3v')[0][:120]}\n")
    (OUT / "index.json").write_text(json.dumps(index))
    return len(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mesh", default="bunny")
    ap.add_argument("--size", type=int, nargs=2, default=[1920, 1080])
    ap.add_argument("--shading", default="phong", choices=["flat", "gouraud", "phong"])
    ap.add_argument("--lights", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seconds", type=float, default=12.0)
    args = ap.parse_args()
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="ombrage-perf-cache-")   # before numba loads
    sys.path.insert(0, str(HERE))
    from scenes import build_scene

    import ombrage

    scene = build_scene(dict(mesh=args.mesh, size=args.size, shading=args.shading, reflection="blinn-phong",
                             lights=args.lights, threads=args.threads))
    for _ in range(3):
        ombrage.render(scene, threads=args.threads).image()
    print(f"pid {os.getpid()}: {write_map()} functions in /tmp/perf-{os.getpid()}.map; rendering for "
          f"{args.seconds:g} s", flush=True)
    end, frames = time.time() + args.seconds, 0
    while time.time() < end:
        ombrage.render(scene, threads=args.threads).image()
        frames += 1
    print(f"{frames} frames, {args.seconds * 1e3 / max(frames, 1):.1f} ms each")


if __name__ == "__main__":
    main()
