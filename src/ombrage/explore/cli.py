"""``ombrage explore SCENE|MESH [--port N] [--host H] [--no-browser]``."""

from __future__ import annotations

import logging
import sys
from pathlib import Path

__all__ = ["add_parser", "run"]


def add_parser(commands) -> None:
    p = commands.add_parser("explore", help="change the scene live in the browser; click a pixel to explain it",
                            description="Serve SCENE (.toml/.json) or MESH on a local web page where every key of "
                            "the scene is a control and the image follows. Prints the page's URL (with its access "
                            "token) first; Ctrl-C stops it.")
    p.add_argument("input", metavar="SCENE|MESH")
    p.add_argument("--port", type=int, default=8765, help="port (default 8765; 0: any free port)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")


def run(args) -> None:
    from ..errors import SceneError
    from .app import bind, serve
    from .server import Explorer
    from .session import load

    try:
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError:
        raise SceneError("the explorer needs its extra: pip install 'ombrage[explore]'", where="explore") from None
    if not 0 <= args.port <= 65535:
        raise SceneError(f"must be a port in [0, 65535], got {args.port}", where="--port")
    scene = load(Path(args.input))
    try:
        sock = bind(args.host, args.port)
    except OSError as error:
        raise SceneError(f"cannot listen on {args.host}:{args.port}: {error.strerror or error}",
                         where="--port") from None
    explorer = Explorer(scene, Path(args.input).resolve().parent, Path(args.input).name, args.host,
                        sock.getsockname()[1])
    print(explorer.url, flush=True)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s", stream=sys.stderr)
    if not args.no_browser:
        import webbrowser

        webbrowser.open(explorer.url)
    try:
        serve(explorer, sock)
    except KeyboardInterrupt:
        pass
    print("stopped", file=sys.stderr)
