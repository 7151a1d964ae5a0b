"""Starting the server: in the foreground (the command line) or on a thread (Jupyter)."""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

from .server import Explorer

__all__ = ["Running", "bind", "explore", "serve"]

WS_MAX_SIZE = 1 << 20            # bytes; messages over server.MAX_MESSAGE are refused by the page's handler


def bind(host: str, port: int) -> socket.socket:
    """A listening socket (port 0: any free one), so the URL is known before serving."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    # no Nagle delay: a frame right after a small reply went out up to a delayed ACK later
    # (accepted sockets inherit it on Linux)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    sock.bind((host, port))
    sock.listen(64)
    sock.set_inheritable(True)
    return sock


def _server(explorer: Explorer, sock: socket.socket):
    import uvicorn

    config = uvicorn.Config(explorer.app(), log_level="warning", ws_max_size=WS_MAX_SIZE, lifespan="off",
                            ws="websockets-sansio", http="h11", access_log=False)
    return uvicorn.Server(config)


def serve(explorer: Explorer, sock: socket.socket) -> None:
    """Serves until Ctrl-C (or SIGTERM), in this thread."""
    _server(explorer, sock).run(sockets=[sock])


class Running:
    """An explorer serving on a thread: ``url``, ``stop()``; shown inline in Jupyter."""

    def __init__(self, explorer: Explorer, server, thread: threading.Thread, height: int) -> None:
        self.explorer, self.server, self.thread, self.height = explorer, server, thread, height

    @property
    def url(self) -> str:
        return self.explorer.url

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=10)

    def _repr_html_(self) -> str:
        from html import escape

        return (f'<iframe src="{escape(self.url)}" width="100%" height="{self.height}" '
                f'style="border: 0" title="ombrage explore"></iframe>')

    def __repr__(self) -> str:
        return f"<ombrage explorer at {self.url}>"


def explore(scene, port: int = 0, host: str = "127.0.0.1", height: int = 760) -> Running:
    """Serves the explorer for ``scene`` (a Scene, or a scene or mesh file) on a background
    thread and returns it; in Jupyter it shows the page inline (an IFrame)."""
    from .session import load

    if isinstance(scene, (str, Path)):
        scene = load(scene)
    folder = Path(scene.source).parent if scene.source else Path.cwd()
    sock = bind(host, port)
    explorer = Explorer(scene, folder, Path(scene.source).name if scene.source else "", host, sock.getsockname()[1])
    server = _server(explorer, sock)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True, name="ombrage-explore")
    thread.start()
    for _ in range(200):                       # until it listens (a few ms)
        if server.started:
            break
        time.sleep(0.01)
    return Running(explorer, server, thread, height)
