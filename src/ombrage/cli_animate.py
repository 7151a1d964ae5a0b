"""``ombrage animate SCENE -o OUT`` and ``ombrage render A B C -o DIR/`` (a job of many
images), with a progress bar, resumable, here or on Dask (``--scheduler``, ``--workers``).

Part of the command line (cli.py registers it): messages follow its contract, one line
``error: FILE: WHERE: WHAT`` and status 2. An interruption keeps the frames written and
says how many; the same command then renders only what is missing.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import sys
import warnings
from pathlib import Path

from .cli import _positive_int  # cli imports this module only inside its functions
from .errors import SceneError, cut

__all__ = ["add_parser", "add_job_flags", "animate", "render_many", "is_folder_output", "Interrupted", "bar_for",
           "notices"]

SCHEDULER_ENV = "OMBRAGE_SCHEDULER"


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (or a stop signal) during a job: ``message`` says what was kept."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


def add_job_flags(parser) -> None:
    """--scheduler, --workers, --quiet: for the commands that render many images."""
    parser.add_argument("--scheduler", metavar="ADDRESS", help="render on this Dask scheduler, e.g. "
                        f"tcp://10.0.0.5:8786 (default ${SCHEDULER_ENV}; needs ombrage[dask])")
    parser.add_argument("--workers", type=_positive_int, metavar="N",
                        help="render on a local Dask cluster of N processes (many small images)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no notices")


def add_parser(commands) -> None:
    from .scene import ENCODINGS, REFLECTIONS, SHADINGS

    p = commands.add_parser("animate", help="render a scene file's [animation] to a video, a GIF or PNG frames",
                            description="Render the frames of SCENE's [animation] table to OUT: a video (.mp4), "
                            "a .gif, or a folder (frames/: 0000.png, 0001.png, ...). Frames already written "
                            "and unchanged are kept: after an interruption, the same command renders the rest.")
    p.add_argument("input", metavar="SCENE")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.mp4, OUT.gif or a folder DIR/")
    p.add_argument("--frames", metavar="A:B", help="render frames A to B-1 only (A:, :B, or one frame K)")
    p.add_argument("--width", type=_positive_int, help="image width in pixels")
    p.add_argument("--height", type=_positive_int, help="image height in pixels")
    p.add_argument("--shading", choices=SHADINGS, help="flat, gouraud or phong")
    p.add_argument("--reflection", choices=REFLECTIONS, help="lambert, phong or blinn-phong")
    p.add_argument("--encoding", choices=ENCODINGS, help="linear or srgb")
    p.add_argument("--samples", type=int, choices=(1, 4, 9, 16), help="supersampling: samples per pixel")
    p.add_argument("--threads", type=_positive_int, help="threads per frame (default: all cores)")
    p.add_argument("--bits", type=int, choices=(8, 16), default=8, help="PNG bit depth of a folder's frames")
    p.add_argument("--alpha", action="store_true", help="an alpha channel in a folder's frames")
    add_job_flags(p)


def is_folder_output(text: str) -> bool:
    """Whether -o names a folder: ends with a separator, or is one."""
    return text.endswith(("/", os.sep)) or Path(text).is_dir()


def notices(args) -> bool:
    """Whether to show a progress bar and notices: stderr is a terminal, no --quiet."""
    return not getattr(args, "quiet", False) and _is_terminal()


def bar_for(args, unit: str, say, description: str = ""):
    from .progress import Bar

    return Bar(unit, notices(args), say, description)


def _is_terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def _cluster(args) -> dict:
    scheduler = args.scheduler if args.scheduler is not None else (
        None if args.workers else os.environ.get(SCHEDULER_ENV, "").strip() or None)
    if args.scheduler and args.workers:
        raise SceneError("give --scheduler (a cluster) or --workers (a local one), not both", where="--workers")
    if scheduler is not None and "://" not in scheduler and ":" not in scheduler:
        raise SceneError(f"expected a scheduler address such as tcp://HOST:8786, got {cut(scheduler)!r}",
                         where="--scheduler" if args.scheduler else f"${SCHEDULER_ENV}")
    return {"scheduler": scheduler, "workers": args.workers}


def _overrides(args) -> dict:
    names = ("width", "height", "shading", "reflection", "encoding", "samples")
    return {k: getattr(args, k) for k in names if getattr(args, k, None) is not None}


def _with_overrides(scene, overrides: dict, reframe: bool):
    """The scene with the flags' settings (checked, errors naming the flag); a bare mesh
    is framed again for a new size (as ``ombrage render`` does)."""
    if not overrides:
        return scene
    try:
        settings = dataclasses.replace(scene.render, **overrides).validated()
    except SceneError as error:
        key = error.where.rpartition(".")[2]
        flag = key if key in overrides else next((k for k in ("width", "height", "samples") if k in overrides), key)
        raise SceneError(error.what, where=f"--{flag}") from None
    out = dataclasses.replace(scene, render=dataclasses.replace(scene.render, **overrides),
                              camera=dataclasses.replace(scene.camera))
    if reframe and ("width" in overrides or "height" in overrides):
        out.render.width, out.render.height = settings.width, settings.height
        out.frame_objects()
    return out


def _check_fits(scene, source, cluster: dict) -> None:
    """``ombrage render``'s memory pre-check (cli._check_memory) for one scene rendered
    here, before anything is rendered: a SceneError naming its file. Not for a cluster (its
    workers' memory is theirs)."""
    from .cli import _check_memory, scene_textures

    if any(cluster.values()):
        return
    try:
        _check_memory(scene.render.validated(), [], ".png", scene_textures(scene))
    except SceneError as error:
        raise SceneError(error.what, str(source), error.where) from None


def _frames(text: str | None, frames: int) -> tuple[int, int]:
    """--frames A:B -> (A, B) within [0, frames]."""
    if text is None:
        return 0, frames
    head, colon, tail = text.partition(":")
    try:
        a = int(head) if head.strip() else 0
        b = (int(tail) if tail.strip() else frames) if colon else a + 1
    except ValueError:
        raise SceneError(f"expected A:B, A:, :B or K (frame numbers), got {cut(text)!r}", where="--frames") from None
    for value in (a, b):
        if value < 0:
            raise SceneError(f"frame numbers start at 0, got {value}", where="--frames")
    if a >= frames or b > frames:
        raise SceneError(f"{max(a, b - 1)} is not a frame of the animation (frames = {frames}: 0 to {frames - 1})",
                         where="--frames")
    if b <= a:
        raise SceneError(f"{text!r} selects no frame (A:B renders A to B-1)", where="--frames")
    return a, b


def _protected(scenes) -> list:
    return sorted({Path(f.path) for scene in scenes for f in scene.inputs})


def animate(args, say) -> None:
    """``ombrage animate``."""
    from . import animation as anim
    from .io.video import VIDEO_MISSING, VIDEO_SUFFIXES
    from .jobs import Output, animation_job

    source, out = Path(args.input), Path(args.output)
    folder = is_folder_output(args.output)
    suffix = out.suffix.lower()
    if not folder and suffix not in VIDEO_SUFFIXES:
        raise SceneError(f"unknown animation output {cut(suffix or '(none)')!r}: write a video (.mp4), a .gif, or "
                         "a folder of PNG frames (end the name with /)", str(out))
    if not folder and (args.bits != 8 or args.alpha):
        raise SceneError("--bits 16 and --alpha are for a folder of PNG frames, not a video", str(out),
                         "--bits" if args.bits != 8 else "--alpha")
    if not folder and out.is_dir():
        raise SceneError("is a directory, not a video file", str(out))
    if not folder and not out.parent.is_dir():
        raise SceneError(f"the output folder {str(out.parent)!r} does not exist", str(out))
    if suffix == ".mp4" and not folder:
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:                       # before rendering anything
            raise SceneError(VIDEO_MISSING, str(out)) from None
    if source.suffix.lower() not in (".toml", ".json"):
        raise SceneError("an animation is a scene file (.toml or .json) with an [animation] table", str(source))
    cluster = _cluster(args)
    animation = anim.load(source)
    if not animation.tracks and animation.orbit is None:
        warnings.warn(f"{source}: nothing is animated (no [animation] tracks, no orbit): every frame is the "
                      "still scene", UserWarning)
    animation.scene = _with_overrides(animation.scene, _overrides(args), reframe=False)
    _check_fits(animation.scene, source, cluster)
    start, stop = _frames(args.frames, animation.frames)
    job = animation_job(animation, start, stop, Output(".png", args.bits, args.alpha))
    frames_folder = out if folder else out.with_name(f".{out.name}.frames")
    protect = _protected([animation.scene])
    if not folder:
        for used in protect:
            if _same(out, used):
                raise SceneError(f"refusing to overwrite {used}, an input of the scene", str(out))
    _run(args, job, frames_folder, protect, cluster, "frame", say,
         kept_where=f"{frames_folder}" + ("" if folder else f" (for {out})"))
    if not folder:
        from .io.video import write_video

        write_video(out, [frames_folder / task.name for task in job.tasks], animation.fps)
        shutil.rmtree(frames_folder, ignore_errors=True)


def render_many(args, say) -> None:
    """``ombrage render A B ... -o DIR/``: one image per input, named after it."""
    from .io.scene_file import load_scene
    from .jobs import Output, scenes_job

    if args.aov:
        raise SceneError("--aov works with one input and an image file as -o", where="--aov")
    folder = Path(args.output)
    inputs = [Path(p) for p in args.input]
    names = {}
    for path in inputs:
        name = f"{path.stem}.png"
        if name in names:
            raise SceneError(f"two inputs would both be written as {name}: {names[name]} and {path}", str(path))
        names[name] = path
    cluster = _cluster(args)
    overrides = _overrides(args)
    scenes = []
    for path in inputs:
        scene = load_scene(path, camera=getattr(args, "camera", None))
        scenes.append((f"{path.stem}.png", _with_overrides(scene, overrides, scene.framed)))
        _check_fits(scenes[-1][1], path, cluster)
    job = scenes_job(scenes, Output(".png", args.bits, args.alpha))
    _run(args, job, folder, _protected([s for _, s in scenes]), cluster, "image", say, kept_where=str(folder))


def _run(args, job, folder: Path, protect, cluster: dict, unit: str, say, kept_where: str) -> None:
    from .jobs import run
    from .progress import compile_notice

    bar = bar_for(args, unit, say)
    try:
        with bar, compile_notice(bar.say, enabled=notices(args) and not any(cluster.values())):
            run(job, folder, threads=args.threads, protect=protect, start=bar.start, done=bar.done, **cluster)
    except KeyboardInterrupt:
        total = len(job.tasks)
        raise Interrupted(f"interrupted; {bar.count} of {total} {unit}s are written in {kept_where}: "
                          "the same command renders the rest") from None


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return False
