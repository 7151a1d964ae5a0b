"""The ``ombrage`` command: the only module that prints or exits.

Bad input of any kind ends with one line ``error: FILE: WHERE: WHAT`` on stderr and exit
status 2; nothing is written, and an existing output file is left as it was.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import warnings
from pathlib import Path

EXIT_BAD_INPUT = 2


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
                                 description="Render SCENE (.toml/.json) or MESH (.obj .ply .stl .off .glb .gltf; "
                                 "auto-framed, default lights) to OUT (.png, .npy or .exr). Flags override the file.")
    render.add_argument("input", metavar="SCENE|MESH")
    render.add_argument("-o", "--output", required=True, metavar="OUT", help="image file to write (.png, .npy, .exr)")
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
    figures = commands.add_parser("figures", help="render the course's figures into a gallery (PNG + index.html)",
                                  description="Render every figure of the course that can be rendered, each from "
                                  "its scene file under examples/figures/, into DIR with an index.html.")
    figures.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write (created if needed)")
    figures.add_argument("--only", default="", metavar="LIST", help="comma-separated figure ids, e.g. fig10,fig14")
    figures.add_argument("--width", type=_positive_int, help="override every figure's width (height keeps the aspect)")
    figures.add_argument("--list", action="store_true", help="list the figures and exit")
    return parser


def _figures(args) -> None:
    from .gallery import build_gallery

    build_gallery(Path(args.output), only=[f.strip() for f in args.only.split(",") if f.strip()],
                  width=args.width, list_only=args.list)


def _render(args) -> None:
    from .errors import SceneError
    from .frame import AOVS
    from .io.images import IMAGE_SUFFIXES
    from .io.scene_file import load_scene
    from .renderer import render

    out, source = Path(args.output), Path(args.input)
    aovs = [a.strip() for a in args.aov.split(",") if a.strip()]
    targets = [out] + [out.with_name(f"{out.stem}.{name}{out.suffix}") for name in aovs]
    for target in targets:
        if target.exists() and source.exists() and target.resolve() == source.resolve():
            raise SceneError("refusing to overwrite the input file", str(target))
        if target.is_dir():
            raise SceneError("is a directory, not an image file", str(target))
    if not out.parent.is_dir():
        raise SceneError(f"the output folder {str(out.parent)!r} does not exist", str(out))
    if out.suffix.lower() not in IMAGE_SUFFIXES:
        raise SceneError(f"unknown image format {out.suffix or '(none)'!r}; use one of {', '.join(IMAGE_SUFFIXES)}",
                         str(out))
    for name in aovs:
        if name not in AOVS:
            raise SceneError(f"unknown AOV {name!r}; choose from {', '.join(AOVS)}", where="--aov")
    scene = load_scene(source)
    overrides = {k: getattr(args, k) for k in ("width", "height", "shading", "reflection", "encoding", "threads",
                                               "samples") if getattr(args, k) is not None}
    try:                                          # before framing or allocating anything
        dataclasses.replace(scene.render, **overrides).check()
    except SceneError as error:
        key = error.where.rpartition(".")[2]
        flag = key if key in overrides else "height" if key == "width" and "height" in overrides else None
        raise SceneError(error.what, "" if flag else scene.source, f"--{flag}" if flag else error.where) from None
    if source.suffix.lower() not in (".toml", ".json") and ("width" in overrides or "height" in overrides):
        scene.render.width = overrides.pop("width", scene.render.width)
        scene.render.height = overrides.pop("height", scene.render.height)
        scene.frame_objects()
    frame = render(scene, aovs=aovs, **overrides)
    frame.save(out, bits=args.bits, alpha=args.alpha)
    frame.save_aovs(out, aovs, bits=args.bits)


def main(argv=None) -> int:
    """Entry point of the console script; returns the exit status."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SystemExit as done:                   # --help, --version
        return done.code if isinstance(done.code, int) else 0
    if args.command is None:
        print("error: no command given; usage: ombrage render SCENE|MESH -o OUT (see 'ombrage --help')",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    from .errors import OmbrageError

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            {"render": _render, "figures": _figures}[args.command](args)
            status = 0
        except OmbrageError as error:
            print(f"error: {_one_line(error.line())}", file=sys.stderr)
            status = EXIT_BAD_INPUT
        except OSError as error:                  # e.g. the output folder is not writable
            print(f"error: {args.output}: cannot write: {error.strerror or error}", file=sys.stderr)
            status = EXIT_BAD_INPUT
        except KeyboardInterrupt:
            print("error: interrupted; nothing was written", file=sys.stderr)
            status = 130
        except MemoryError:
            print(f"error: {args.input}: not enough memory for this render", file=sys.stderr)
            status = EXIT_BAD_INPUT
    for w in caught:
        if issubclass(w.category, UserWarning):
            print(f"warning: {_one_line(str(w.message))}", file=sys.stderr)
    return status


def _one_line(text: str) -> str:
    return " ".join(text.splitlines())


if __name__ == "__main__":
    sys.exit(main())
