"""The explorer's web server: an ASGI app (Starlette) served by uvicorn.

Starlette and uvicorn: the reference ASGI server and the small, well-kept toolkit on it
(routing, static files, WebSockets, an in-process test client), nothing more; the page
is plain HTML, CSS and JavaScript modules from ``static/`` (no build step, no CDN).

Security: every request and WebSocket needs the token (query ``token=``, header
``Authorization: token T``, or the path ``/static/T/...`` of the page's own files), else
403; the Host header must name this server (DNS rebinding), and a WebSocket's Origin
must be this server's page. The page's scene reads files only under its folder
(paths.py). Per page one render at a time, the latest: requests that come while one
renders replace each other, so a burst of fifty costs two frames, not fifty.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import logging
import secrets
import struct
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from .session import Page

__all__ = ["MAX_MESSAGE", "Explorer"]

log = logging.getLogger("ombrage.explore")
STATIC = Path(__file__).resolve().parent / "static"
MAX_MESSAGE = 64 * 1024          # bytes: a page's messages are small; larger ones are refused
MAX_PAGES = 16                   # pages whose state is kept (the oldest goes first)
LOOPBACK = ("127.0.0.1", "localhost", "[::1]")


class Explorer:
    """The server's state: the scene it opened, its pages, its token and allowed hosts."""

    def __init__(self, scene, folder: Path, name: str = "", host: str = "127.0.0.1", port: int = 0,
                 token: str | None = None) -> None:
        self.scene, self.folder, self.name = scene, Path(folder), name
        self.host, self.port = host, port
        self.token = token or secrets.token_urlsafe(24)
        self.pages: dict = {}
        self.last_page = None
        self.executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="ombrage-render")

    # -- hosts, origins, tokens ---------------------------------------------------------
    def allowed_hosts(self) -> set:
        names = set(LOOPBACK)
        if self.host not in ("0.0.0.0", "::", ""):
            names.add(f"[{self.host}]" if ":" in self.host else self.host)
        return {f"{name}:{self.port}" for name in names}

    def host_ok(self, host: str) -> bool:
        if self.host in ("0.0.0.0", "::", ""):           # bound to every address: the token guards it
            return bool(host)
        return host.lower() in self.allowed_hosts()

    def token_ok(self, scope) -> bool:
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        given = query.get("token", [""])[0]
        if not given:
            headers = dict(scope.get("headers") or [])
            auth = headers.get(b"authorization", b"").decode("latin-1")
            given = auth[6:] if auth.lower().startswith("token ") else ""
        if not given and scope["path"].startswith("/static/"):
            given = scope["path"].split("/")[2]
        return bool(given) and hmac.compare_digest(given.encode(), self.token.encode())

    @property
    def url(self) -> str:
        host = "127.0.0.1" if self.host in ("0.0.0.0", "", "::") else self.host
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{self.port}/?token={self.token}"

    # -- pages ----------------------------------------------------------------------
    def page(self, page_id: str) -> Page:
        page = self.pages.get(page_id)
        if page is None:
            page = Page(self._initial_copy(), self.folder, self.name)
            self.pages[page_id] = page
            while len(self.pages) > MAX_PAGES:
                del self.pages[next(iter(self.pages))]
        self.last_page = page
        return page

    def _initial_copy(self):
        from ..keys import snapshot

        return snapshot(self.scene)

    # -- the app --------------------------------------------------------------------
    def app(self):
        from starlette.applications import Starlette
        from starlette.responses import HTMLResponse, PlainTextResponse
        from starlette.routing import Mount, Route, WebSocketRoute
        from starlette.staticfiles import StaticFiles

        async def index(request):
            page_id = secrets.token_hex(8)
            html = (STATIC / "index.html").read_text(encoding="utf-8")
            html = html.replace("{{TOKEN}}", self.token).replace("{{PAGE}}", page_id)
            return HTMLResponse(html, headers={"Cache-Control": "no-store", "Referrer-Policy": "no-referrer"})

        async def scene_toml(request):
            page = self.pages.get(request.query_params.get("page", "")) or self.last_page
            text = page.scene_toml() if page else Page(self.scene, self.folder).scene_toml()
            return PlainTextResponse(text, media_type="application/toml",
                                     headers={"Content-Disposition": 'attachment; filename="scene.toml"'})

        routes = [Route("/", index), Route("/scene.toml", scene_toml),
                  WebSocketRoute("/ws", self._websocket),
                  Mount("/static/{token}", app=StaticFiles(directory=STATIC))]
        return _Guard(self, Starlette(routes=routes))

    async def _websocket(self, websocket):
        await _Connection(self, websocket).serve()


class _Guard:
    """ASGI middleware: Host, token and (WebSockets) Origin checks before anything else."""

    def __init__(self, explorer: Explorer, app) -> None:
        self.explorer, self.app = explorer, app

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers") or []}
        why = None
        if not self.explorer.host_ok(headers.get("host", "")):
            why = f"Host {headers.get('host', '')!r} is not this server's"
        elif not self.explorer.token_ok(scope):
            why = "no valid token"
        elif scope["type"] == "websocket":
            origin = urlsplit(headers.get("origin", ""))
            if origin.scheme not in ("http", "https") or not self.explorer.host_ok(origin.netloc) \
                    or origin.netloc.lower() != headers.get("host", "").lower():
                why = f"Origin {headers.get('origin', '')!r} is not this server's page"
        if why is None:
            return await self.app(scope, receive, send)
        log.warning("refused %s %s: %s", scope["type"], scope.get("path"), why)
        if scope["type"] == "websocket":
            await receive()                                   # the connect event, then the refusal (HTTP 403)
            await send({"type": "websocket.close", "code": 1008})
            return
        body = f"403 Forbidden: {why}\n".encode()
        await send({"type": "http.response.start", "status": 403,
                    "headers": [(b"content-type", b"text/plain; charset=utf-8"),
                                (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


def pack_frame(header: dict, data: bytes) -> bytes:
    """A binary WebSocket message: 4 bytes (big-endian) header length, the header JSON, the image."""
    head = json.dumps(header).encode()
    return struct.pack(">I", len(head)) + head + data


class _Connection:
    """One page's WebSocket: messages in, replies and frames out; renders latest-wins."""

    def __init__(self, explorer: Explorer, websocket) -> None:
        self.explorer, self.ws = explorer, websocket
        self.page = explorer.page(websocket.query_params.get("page", "") or secrets.token_hex(8))
        self.wake = asyncio.Event()
        self.render_mode = None          # the latest render asked for, not yet begun
        self.explain_at = None           # the latest pixel to explain, not yet begun
        self.seq = 0                     # the last message's number (the page numbers them)
        self.busy = False
        self.last_exact = False          # whether the last frame sent was exact

    async def serve(self) -> None:
        from starlette.websockets import WebSocketDisconnect

        await self.ws.accept()
        worker = asyncio.create_task(self._worker())
        try:
            await self._send(self.page.description())
            self._want("exact")
            while True:
                text = await self.ws.receive_text()
                await self._message(text)
        except WebSocketDisconnect:
            pass
        except Exception:                                    # a bug: log it, keep the server
            log.exception("page connection failed")
        finally:
            worker.cancel()

    async def _message(self, text: str) -> None:
        if len(text) > MAX_MESSAGE:
            log.warning("refused a message of %d bytes (at most %d)", len(text), MAX_MESSAGE)
            return await self._send({"type": "error", "key": "message",
                                     "message": f"message too large ({len(text)} bytes; at most {MAX_MESSAGE})"})
        try:
            message = json.loads(text)
            if not isinstance(message, dict):
                raise TypeError("a message must be a JSON object")
            seq = message.get("seq", self.seq)
            self.seq = seq if isinstance(seq, int) and not isinstance(seq, bool) else self.seq
            replies, mode, explain_at = self.page.handle(message)
        except (ValueError, TypeError, KeyError) as error:    # malformed: refused, logged, nothing changed
            log.warning("refused a malformed message: %s", error)
            return await self._send({"type": "error", "key": "message", "message": f"refused: {error}"})
        if mode:                         # asked for first, so that the replies do not say idle
            self._want(mode)
        if explain_at:
            self.explain_at = explain_at
            self.wake.set()
        for reply in replies:
            await self._send(reply)

    def _want(self, mode: str) -> None:
        self.render_mode = mode          # replaces any request not yet begun: latest wins
        self.wake.set()

    def _idle(self) -> bool:
        return not self.busy and self.render_mode is None and self.explain_at is None and self.last_exact

    async def _send(self, message: dict) -> None:
        await self.ws.send_text(json.dumps({**message, "ack": self.seq, "idle": self._idle()}))

    async def _worker(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            await self.wake.wait()
            self.wake.clear()
            while self.render_mode or self.explain_at:
                self.busy = True
                try:
                    if self.render_mode:
                        await self._render(loop)
                    else:
                        at, self.explain_at = self.explain_at, None
                        reply = await loop.run_in_executor(self.explorer.executor, self.page.explain_job(*at))
                        self.busy = False
                        await self._send(reply)
                except asyncio.CancelledError:
                    raise
                except Exception as error:                   # a render that failed: say so, keep serving
                    log.exception("render failed")
                    self.busy = False
                    await self._send({"type": "error", "key": "render", "message": f"render failed: {error}"})
                finally:
                    self.busy = False

    async def _render(self, loop) -> None:
        mode, self.render_mode = self.render_mode, None
        job = self.page.job(mode, self.seq)
        header, data, frame = await loop.run_in_executor(self.explorer.executor, job.run)
        if frame is not None:
            self.page.keep_exact(job.version, frame)
        self.busy = False
        self.last_exact = mode == "exact" and job.version == self.page.version
        header.update(ack=job.seq, idle=self._idle() and job.seq == self.seq)
        await self.ws.send_bytes(pack_frame(header, data))
