"""The ``ombrage`` command: the only module that prints or exits.

Bad input of any kind ends with one line ``error: FILE: WHERE: WHAT`` on stderr and exit
status 2; nothing is written, and an existing output file is left as it was.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import signal
import sys
import threading
import warnings
from pathlib import Path

from .errors import cut

EXIT_BAD_INPUT = 2          # bad input: one line "error: FILE: WHERE: WHAT"
EXIT_INTERNAL = 1           # a bug in ombrage (still one line)
EXIT_INTERRUPTED = 130      # Ctrl-C, SIGTERM, SIGHUP, ... (STOP_SIGNALS): nothing written


class _UsageError(Exception):
    """A command line that argparse rejects (printed as one line, not usage + error)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise _UsageError(f"{message} (see '{self.prog} --help')")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def _parser() -> argparse.ArgumentParser:
    from . import __version__
    from .frame import AOVS
    from .scene import ENCODINGS, REFLECTIONS, SHADINGS

    parser = _Parser(prog="ombrage", description="Render meshes on the CPU with the "
                                     "local-illumination pipeline of the course (no GPU, no display).")
    parser.add_argument("--version", action="version", version=f"ombrage {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    render = commands.add_parser("render", help="render a scene file or a bare mesh to an image",
                                 description="Render SCENE (.toml/.json), a glTF scene (.glb .gltf: its nodes, camera "
                                 "and lights) or MESH (.obj .ply .stl .off; auto-framed, default lights) to OUT "
                                 "(.png, .npy or .exr). Flags override the file.")
    render.add_argument("input", metavar="SCENE|MESH", nargs="+", help="one input, or several with -o DIR/")
    render.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="image file to write (.png, .npy, .exr), or a folder DIR/ (one PNG per input)")
    render.add_argument("--width", type=_positive_int, help="image width in pixels")
    render.add_argument("--height", type=_positive_int, help="image height in pixels")
    render.add_argument("--shading", choices=SHADINGS, help="flat, gouraud or phong")
    render.add_argument("--reflection", choices=REFLECTIONS, help="lambert, phong or blinn-phong")
    render.add_argument("--encoding", choices=ENCODINGS, help="linear (pixel = clamp(I)) or srgb")
    render.add_argument("--bits", type=int, choices=(8, 16), default=8, help="PNG bit depth (default 8)")
    render.add_argument("--threads", type=_positive_int, help="threads (default: all cores, or $OMBRAGE_THREADS)")
    render.add_argument("--aov", default="", metavar="LIST",
                        help=f"also write these, comma-separated, as OUT-stem.NAME.suffix: {','.join(AOVS)}")
    render.add_argument("--alpha", action="store_true", help="write an alpha channel (coverage)")
    render.add_argument("--samples", type=int, choices=(1, 4, 9, 16), help="supersampling: samples per pixel")
    render.add_argument("--camera", metavar="NAME", help="a glTF's camera to look through (default: its first)")
    from .cli_animate import add_job_flags
    from .cli_animate import add_parser as add_animate
    add_job_flags(render)
    figures = commands.add_parser("figures", help="render the course's figures into a gallery (PNG + index.html)",
                                  description="Render every figure of the course that can be rendered, each from "
                                  "its scene file (shipped with ombrage), into DIR with an index.html.")
    figures.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write (created if needed)")
    figures.add_argument("--only", default="", metavar="LIST", help="comma-separated figure ids, e.g. fig10,fig14")
    figures.add_argument("--width", type=_positive_int, help="override every figure's width (height keeps the aspect)")
    figures.add_argument("--list", action="store_true", help="list the figures and exit")
    figures.add_argument("--quiet", action="store_true", help="no progress bar, no notices")
    add_animate(commands)
    from .explore.cli import add_parser as add_explore
    add_explore(commands)
    from .convert import add_parser as add_convert
    add_convert(commands)
    return parser


def _figures(args) -> None:
    from .cli_animate import bar_for, notices
    from .gallery import build_gallery
    from .progress import compile_notice

    with bar_for(args, "figure", _say) as bar, compile_notice(bar.say, notices(args)):
        result = build_gallery(Path(args.output), only=[f.strip() for f in args.only.split(",") if f.strip()],
                               width=args.width, list_only=args.list, progress=bar)
    if args.list:
        print("\n".join(result))


def _render(args) -> None:
    from .cli_animate import notices, render_many
    from .errors import SceneError
    from .io.files import os_reason
    from .io.scene_file import load_scene
    from .progress import compile_notice
    from .renderer import render

    if len(args.input) > 1 or args.output.endswith(("/", os.sep)):
        return render_many(args, _say)
    if args.scheduler or args.workers:
        raise SceneError("Dask renders many images: give several inputs and -o DIR/", where="--workers"
                         if args.workers else "--scheduler")
    args.input = args.input[0]
    out, source = Path(args.output), Path(args.input)
    aovs = list(dict.fromkeys(a.strip() for a in args.aov.split(",") if a.strip()))
    targets = [out] + [out.with_name(f"{out.stem}.{name}{out.suffix}") for name in aovs]
    _check_outputs(targets, source, aovs)
    try:
        scene = load_scene(source, camera=args.camera)
    except OSError as e:                          # a last net: every reader names the file it cannot read
        raise SceneError(os_reason(e), e.filename or str(source)) from None
    for target in targets:                        # nor any file the scene was read from
        for used in scene.inputs:
            if _same_file(target, used.path):
                raise SceneError(f"refusing to overwrite {used.path}, {INPUT_KINDS.get(used.kind, 'an input')} "
                                 "of the scene", str(target))
    overrides = {k: getattr(args, k) for k in ("width", "height", "shading", "reflection", "encoding", "threads",
                                               "samples") if getattr(args, k) is not None}
    try:                                          # before framing or allocating anything
        settings = dataclasses.replace(scene.render, **overrides).validated()
        _check_memory(settings, aovs, out.suffix.lower(), scene_textures(scene))
    except SceneError as error:
        key = error.where.rpartition(".")[2]
        size = ("width", "height", "samples")
        flag = (key if key in overrides else
                next((k for k in size if k in overrides), None) if key in ("width", "samples") else None)
        raise SceneError(error.what, "" if flag else scene.source, f"--{flag}" if flag else error.where) from None
    if scene.framed and ("width" in overrides or "height" in overrides):      # a bare mesh: framed anew
        scene.render.width = overrides.pop("width", scene.render.width)
        scene.render.height = overrides.pop("height", scene.render.height)
        scene.frame_objects()
    with compile_notice(_say, notices(args)):
        frame = render(scene, aovs=aovs, **overrides)
    _check_finite(frame, out)
    _write_all(frame, out, aovs, args.bits, args.alpha)


def _check_outputs(targets: list, source: Path, aovs: list) -> None:
    """SceneError for an output that cannot be written: the input itself, a folder, a
    missing folder, an unknown format or AOV (before the scene is even read)."""
    from .errors import SceneError
    from .frame import AOVS
    from .io.images import IMAGE_SUFFIXES

    out = targets[0]
    for target in targets:
        if _same_file(target, source):
            raise SceneError("refusing to overwrite the input file", str(target))
        if target.is_dir():
            raise SceneError("is a directory, not an image file", str(target))
    if not out.parent.is_dir():
        raise SceneError(f"the output folder {str(out.parent)!r} does not exist", str(out))
    if out.suffix.lower() not in IMAGE_SUFFIXES:
        raise SceneError(f"unknown image format {cut(out.suffix or '(none)')!r}; "
                         f"use one of {', '.join(IMAGE_SUFFIXES)}",
                         str(out))
    for name in aovs:
        if name not in AOVS:
            raise SceneError(f"unknown AOV {cut(name)!r}; choose from {', '.join(AOVS)}", where="--aov")


def _same_file(a: Path, b: Path) -> bool:
    """Whether a and b name the same existing file (through links, hard links included)."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


# how the overwrite refusal names each kind of input file (Scene.inputs)
INPUT_KINDS = {"scene file": "the scene file", "mesh file": "a mesh", "material file": "a material (MTL) file",
               "image file": "a texture", "glTF buffer": "a glTF buffer"}


# The pre-flight memory estimate: bytes per sample (width x height x samples), per output
# pixel and per texture texel, each at least the peak resident memory measured for it
# beyond a warm-up render, within 2x (tests/test_robustness.py checks both; the
# measurements are in docs/performance.md, Memory).
BYTES_PER_SAMPLE = 30           # colour, depth, the 8-bit image, a tile's buffers per thread
BYTES_PER_NORMAL_SAMPLE = 180   # --aov normal: the fragments kept for it, the interpolated normals
BYTES_PER_COMPONENT_SAMPLE = 56  # any of emission, ambient, diffuse, specular: all four at once
BYTES_PER_OUTPUT_PIXEL = {".png": 6, ".exr": 36, ".npy": 24}   # encoding the image
BYTES_PER_DEPTH_PIXEL = {".png": 16, ".exr": 14, ".npy": 4}    # --aov depth, normalised for a PNG
BYTES_PER_FRAME = 1 << 20        # whatever the size: a tile's buffers per thread, the packed tables
# Textures: a loaded texture holds its texels once, compactly (4 bytes a texel for an 8-bit
# image, 8 for a 16-bit one, 16 for a float one: texture.py), already in memory when the
# check runs. A frame adds what texture.pack_bytes counts, exactly from the sizes: the
# mipmaps of a trilinear texture the first time (float32 RGBA, 16/3 bytes a texel of level 0)
# and the largest texture moved when a frame's several textures are gathered into one
# buffer (once). tests/test_robustness.py measures it (docs/performance.md, Memory).


def _available_memory() -> int | None:
    """Bytes this process may still allocate (Linux: MemAvailable, capped by the cgroup), or None."""
    avail = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                avail = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        used = int(Path("/sys/fs/cgroup/memory.current").read_text().strip())
        if limit != "max" and avail is not None:
            avail = min(avail, int(limit) - used)
    except (OSError, ValueError):
        pass
    return avail


def memory_estimate(settings, aovs, suffix: str = ".png", texture_bytes: int = 0) -> int:
    """Bytes a render of ``settings`` (checked) with ``aovs`` written as ``suffix`` needs
    beyond what the loaded scene holds: at least its measured peak (see the constants);
    ``texture_bytes``: what its textures add (texture.pack_bytes)."""
    samples = settings.width * settings.height * settings.samples
    pixels = settings.width * settings.height
    per_sample = BYTES_PER_SAMPLE
    if "normal" in aovs:
        per_sample += BYTES_PER_NORMAL_SAMPLE
    if any(name in ("emission", "ambient", "diffuse", "specular") for name in aovs):
        per_sample += BYTES_PER_COMPONENT_SAMPLE
    per_pixel = BYTES_PER_OUTPUT_PIXEL.get(suffix, max(BYTES_PER_OUTPUT_PIXEL.values()))
    if "depth" in aovs:
        per_pixel += BYTES_PER_DEPTH_PIXEL.get(suffix, max(BYTES_PER_DEPTH_PIXEL.values()))
    return BYTES_PER_FRAME + samples * per_sample + pixels * per_pixel + texture_bytes


def scene_textures(scene) -> list:
    """Every texture of the scene's materials, each once."""
    seen = {}
    for obj in scene.objects:
        for texture in obj.material.maps():
            if texture is not None:
                seen[id(texture)] = texture
    return list(seen.values())


def _check_memory(settings, aovs, suffix: str = ".png", textures=()) -> None:
    """Refuse, before allocating anything, a render bigger than the memory left."""
    from .errors import SceneError
    from .texture import pack_bytes

    texture_bytes = pack_bytes(list(textures))
    need = memory_estimate(settings, aovs, suffix, texture_bytes)
    avail = _available_memory()
    if avail is not None and need > avail:
        size = f"{settings.width}x{settings.height}"
        if settings.samples > 1:
            size += f" with {settings.samples} samples per pixel"
        if texture_bytes:
            texels = sum(h * w for h, w in {id(t.texels): t.shape for t in textures}.values())
            size += f" and {texels / 1e6:.1f} million texels of textures"
        raise SceneError(f"{size} would need about {need / 2**30:.1f} GiB of memory, but only "
                         f"{max(avail, 0) / 2**30:.1f} GiB is available", where="render.width")


def _check_finite(frame, out: Path) -> None:
    """Never write NaN: a non-finite pixel is a bug, reported, and written as 0."""
    import numpy as np

    arrays = [("colour", frame.color)] + [(name, a) for name, a in frame.aovs.items()]
    for name, a in arrays:
        bad = ~np.isfinite(a)
        if bad.any():
            warnings.warn(f"{out}: {int(bad.any(axis=-1).sum()) if a.ndim == 3 else int(bad.sum())} "
                          f"{name} pixels were not finite (a bug in ombrage): written as 0", UserWarning)
            if a is frame.color:                  # the renderer's colour is read-only (Frame.image8)
                frame.color = a = a.copy()
            a[bad] = 0.0


def _write_all(frame, out: Path, aovs, bits: int, alpha: bool) -> None:
    """Writes the image and its AOVs all or nothing: into a temporary folder beside ``out``,
    then renamed into place (with Ctrl-C held back during the renames)."""
    import shutil
    import tempfile

    from .errors import ImageError, OmbrageError

    folder = out.parent
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".part", dir=folder))
    except OSError as e:
        raise ImageError(f"cannot write: {e.strerror or e}", str(out)) from None
    try:
        tmp = staging / out.name
        try:
            frame.save(tmp, bits=bits, alpha=alpha)
            written = [tmp] + [Path(p) for p in frame.save_aovs(tmp, aovs, bits=bits)]
        except OmbrageError as error:             # name the file the user asked for, not ours
            if error.file and Path(error.file).parent == staging:
                error = type(error)(error.what, str(out.with_name(Path(error.file).name)), error.where)
            raise error from None
        except OSError as e:
            raise ImageError(f"cannot write: {e.strerror or e}", str(out)) from None
        with _signals_held():
            for path in written:
                final = out.with_name(path.name)
                try:
                    os.replace(path, final)
                except OSError as e:
                    raise ImageError(f"cannot write: {e.strerror or e}", str(final)) from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)


class _Terminated(KeyboardInterrupt):
    """A signal that asks the process to end (SIGTERM, SIGHUP, ...), handled as Ctrl-C:
    clean up, write nothing."""


# Every signal whose default action ends the process and that someone sends to stop a
# program: each is handled as Ctrl-C is (the render stops, the staging folder of the
# outputs is removed, nothing is written, the old outputs stay, exit status 130). SIGHUP:
# a closed terminal or a dropped ssh session; SIGQUIT (Ctrl-\): its core dump would hold
# nothing a user wants. Left as they are: SIGPIPE (Python ignores it: a closed stderr
# never stops a render, and the render's result is still written), SIGPROF and
# SIGVTALRM (profilers' timers), and SIGKILL, which cannot be caught (docs/files.md).
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT", "SIGALRM",
                                                        "SIGUSR1", "SIGUSR2", "SIGXCPU") if hasattr(signal, name))


@contextlib.contextmanager
def _signals_held():
    """Holds the stop signals back while the outputs are renamed into place: once begun,
    the renames finish (the work is done; the signal is then ignored)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = {sig: signal.signal(sig, lambda *_: None) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in held.items():
            signal.signal(sig, handler)


def _raise_terminated(signum, frame):
    """The first stop signal interrupts; any further one is ignored, so that the clean-up
    it starts (removing the staging folder) runs to its end."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    raise _Terminated()


def _say(line: str) -> None:
    """Prints one line to stderr; a stderr that is gone (a closed terminal after SIGHUP, a
    closed pipe) is no error: later lines go nowhere."""
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        try:
            sys.stderr = open(os.devnull, "w")      # nor at exit, when Python flushes it
        except OSError:
            pass


def main(argv=None) -> int:
    """Entry point of the console script; returns the exit status."""
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = {sig: signal.signal(sig, _raise_terminated) for sig in STOP_SIGNALS} if in_main_thread else {}
    try:
        return _main(argv)
    except KeyboardInterrupt:                     # before or after the command itself
        _say("error: interrupted; nothing was written")
        return EXIT_INTERRUPTED
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def _main(argv) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as error:
        _say(f"error: {cut(str(error), 1000)}")
        return EXIT_BAD_INPUT
    except SystemExit as done:                   # --help, --version
        return done.code if isinstance(done.code, int) else 0
    if args.command is None:
        _say("error: no command given; usage: ombrage render SCENE|MESH -o OUT (see 'ombrage --help')")
        return EXIT_BAD_INPUT
    from .errors import OmbrageError

    subject = getattr(args, "input", None) or args.output
    subject = subject[0] if isinstance(subject, list) else subject
    shown = set()

    def show(message, category, filename, lineno, file=None, line=None):
        text = f"warning: {_one_line(str(message))}"
        if issubclass(category, UserWarning) and text not in shown:   # as they happen, once each
            shown.add(text)
            _say(text)

    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = show
        try:
            from .cli_animate import animate
            from .convert import run as _convert
            from .explore.cli import run as _explore
            said = {"render": _render, "figures": _figures, "explore": _explore, "convert": _convert,
                    "animate": lambda a: animate(a, _say)}[args.command](args)
            for line in said if args.command == "convert" else ():
                _say(_one_line(line))
            status = 0
        except OmbrageError as error:
            _say(f"error: {_one_line(error.line())}")
            status = EXIT_BAD_INPUT
        except OSError as error:                  # a last net: the readers and writers name their files
            named = f"{error.filename}: " if error.filename else f"{args.output}: cannot write: "
            _say(f"error: {_one_line(named + str(error.strerror or error))}")
            status = EXIT_BAD_INPUT
        except KeyboardInterrupt as stop:             # a job's says what it kept (cli_animate.Interrupted)
            _say(f"error: {getattr(stop, 'message', 'interrupted; nothing was written')}")
            status = EXIT_INTERRUPTED
        except MemoryError:
            _say(f"error: {subject}: not enough memory for this render")
            status = EXIT_BAD_INPUT
        except RecursionError:
            _say(f"error: {subject}: nested too deeply to process")
            status = EXIT_BAD_INPUT
        except Exception as error:                # a bug: still one line, unless debugging
            if os.environ.get("OMBRAGE_DEBUG"):
                raise
            what = _one_line(str(error))[:300]
            _say(f"error: {subject}: internal error ({type(error).__name__}{': ' + what if what else ''}); "
                 "this is a bug in ombrage (set OMBRAGE_DEBUG=1 for the traceback)")
            status = EXIT_INTERNAL
    return status


MAX_LINE_CHARS = 2000       # a message line's length at most (paths included): never a 100 MB line


def _one_line(text: str) -> str:
    return cut(" ".join(text.splitlines()), MAX_LINE_CHARS)


if __name__ == "__main__":
    sys.exit(main())
