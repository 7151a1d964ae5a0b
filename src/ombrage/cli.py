"""The ``ombrage`` command: the only module that prints or exits.

Bad input of any kind ends with one line ``error: FILE: WHERE: WHAT`` on stderr and exit
status 2; nothing is written, and an existing output file is left as it was.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

EXIT_BAD_INPUT = 2


def _parser() -> argparse.ArgumentParser:
    from . import __version__
    from .frame import AOVS
    from .scene import ENCODINGS, REFLECTIONS, SHADINGS

    parser = argparse.ArgumentParser(prog="ombrage", description="Render meshes on the CPU with the "
                                     "local-illumination pipeline of the course (no GPU, no display).")
    parser.add_argument("--version", action="version", version=f"ombrage {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    render = commands.add_parser("render", help="render a scene file or a bare mesh to an image",
                                 description="Render SCENE (.toml/.json) or MESH (.obj .ply .stl .off .glb .gltf; "
                                 "auto-framed, default lights) to OUT (.png, .npy or .exr). Flags override the file.")
    render.add_argument("input", metavar="SCENE|MESH")
    render.add_argument("-o", "--output", required=True, metavar="OUT", help="image file to write (.png, .npy, .exr)")
    render.add_argument("--width", type=int, help="image width in pixels")
    render.add_argument("--height", type=int, help="image height in pixels")
    render.add_argument("--shading", choices=SHADINGS, help="flat, gouraud or phong")
    render.add_argument("--reflection", choices=REFLECTIONS, help="lambert, phong or blinn-phong")
    render.add_argument("--encoding", choices=ENCODINGS, help="linear (pixel = clamp(I)) or srgb")
    render.add_argument("--bits", type=int, choices=(8, 16), default=8, help="PNG bit depth (default 8)")
    render.add_argument("--threads", type=int, help="threads (default: all cores, or $OMBRAGE_THREADS)")
    render.add_argument("--aov", default="", metavar="LIST",
                        help=f"also write these, comma-separated, as OUT-stem.NAME.suffix: {','.join(AOVS)}")
    render.add_argument("--alpha", action="store_true", help="write an alpha channel (coverage)")
    return parser


def _render(args) -> None:
    from .errors import SceneError
    from .frame import AOVS
    from .io.images import IMAGE_SUFFIXES
    from .io.scene_file import load_scene
    from .renderer import render

    out = Path(args.output)
    if out.suffix.lower() not in IMAGE_SUFFIXES:
        raise SceneError(f"unknown image format {out.suffix or '(none)'!r}; use one of {', '.join(IMAGE_SUFFIXES)}",
                         str(out))
    source = Path(args.input)
    if out.exists() and source.exists() and out.resolve() == source.resolve():
        raise SceneError("refusing to overwrite the input file", str(out))
    aovs = [a.strip() for a in args.aov.split(",") if a.strip()]
    for name in aovs:
        if name not in AOVS:
            raise SceneError(f"unknown AOV {name!r}; choose from {', '.join(AOVS)}", where="--aov")
    scene = load_scene(source)
    overrides = {k: getattr(args, k) for k in ("width", "height", "shading", "reflection", "encoding", "threads")
                 if getattr(args, k) is not None}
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
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    from .errors import OmbrageError

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            _render(args)
            status = 0
        except OmbrageError as error:
            print(f"error: {error.line()}", file=sys.stderr)
            status = EXIT_BAD_INPUT
        except KeyboardInterrupt:
            print("error: interrupted; nothing was written", file=sys.stderr)
            status = 130
        except MemoryError:
            print(f"error: {args.input}: not enough memory for this render", file=sys.stderr)
            status = EXIT_BAD_INPUT
    for w in caught:
        if not issubclass(w.category, (DeprecationWarning, PendingDeprecationWarning)):
            print(f"warning: {w.message}", file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
