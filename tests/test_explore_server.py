"""The explorer's server without a browser: token, Host and Origin checks, the page's
messages, latest-wins rendering, the saved scene bit for bit, file confinement, the CLI."""

import io
import json
import os
import signal
import struct
import subprocess
import sys
import time
import tomllib
import urllib.request
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("httpx")
from PIL import Image  # noqa: E402

with warnings.catch_warnings():                      # newer Starlette asks for httpx2; httpx still works
    warnings.simplefilter("ignore")
    from starlette.testclient import TestClient  # noqa: E402
from starlette.websockets import WebSocketDisconnect  # noqa: E402

import ombrage  # noqa: E402
from ombrage.explore import frames  # noqa: E402
from ombrage.explore.server import MAX_MESSAGE, Explorer  # noqa: E402
from ombrage.gallery.build import figures_folder  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PORT = 8765
HOST = {"host": f"127.0.0.1:{PORT}"}                 # the test client's WebSockets say "testserver"
ORIGIN = {**HOST, "origin": f"http://127.0.0.1:{PORT}"}


def load(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ombrage.load_scene(path)


@pytest.fixture()
def explorer():
    scene = load(figures_folder() / "fig08_n_020.toml")
    scene.render.width, scene.render.height = 80, 60
    return Explorer(scene, figures_folder(), "fig08_n_020.toml", "127.0.0.1", PORT, token="secret")


@pytest.fixture()
def client(explorer):
    with TestClient(explorer.app(), base_url=f"http://127.0.0.1:{PORT}") as c:
        yield c


class Page:
    """A WebSocket client of the page's protocol."""

    def __init__(self, ws):
        self.ws, self.seq = ws, 0

    def send(self, **message):
        self.seq += 1
        self.ws.send_text(json.dumps({**message, "seq": self.seq}))

    def receive(self):
        message = self.ws.receive()
        if message.get("bytes") is not None:
            data = message["bytes"]
            (length,) = struct.unpack(">I", data[:4])
            header = json.loads(data[4:4 + length])
            return header, data[4 + length:]
        return json.loads(message["text"]), None

    def until(self, kind, idle=False, limit=200):
        """Messages until one of ``kind`` (idle: an idle one answering the last message)."""
        seen = []
        for _ in range(limit):
            message, data = self.receive()
            seen.append((message, data))
            assert not (message["type"] == "error" and message["key"] == "render"), message
            if message["type"] == kind and (not idle or (message["idle"] and message["ack"] == self.seq)):
                return message, data, seen
        raise AssertionError(f"no {kind} message in {limit}")


def connect(client, page="p1", **headers):
    return client.websocket_connect(f"/ws?token=secret&page={page}", headers={**ORIGIN, **headers})


def png(data):
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


# --- security -------------------------------------------------------------------------

@pytest.mark.parametrize("path", ["/", "/scene.toml", "/static/wrong/explore.js", "/static/explore.js",
                                  "/?token=wrong"])
def test_every_request_needs_the_token(client, path):
    response = client.get(path)
    assert response.status_code == 403 and "Forbidden" in response.text


def test_the_token_opens_the_page_and_its_files(client):
    page = client.get("/?token=secret")
    assert page.status_code == 200 and "/static/secret/explore.js" in page.text
    for name in ("explore.js", "controls.js", "explore.css"):
        assert client.get(f"/static/secret/{name}").status_code == 200
    assert client.get("/scene.toml", headers={"Authorization": "token secret"}).status_code == 200
    escaped = client.get("/static/secret/%2e%2e/server.py")
    assert escaped.status_code in (403, 404) and "Explorer" not in escaped.text


def test_a_foreign_host_header_is_refused_dns_rebinding(client):
    assert client.get("/?token=secret", headers={"host": f"evil.example:{PORT}"}).status_code == 403
    assert client.get("/?token=secret", headers={"host": "127.0.0.1:9999"}).status_code == 403
    assert client.get("/?token=secret", headers={"host": f"localhost:{PORT}"}).status_code == 200


@pytest.mark.parametrize("url, headers", [("/ws?page=a", ORIGIN), ("/ws?token=wrong", ORIGIN),
                                          ("/ws?token=secret", {**HOST, "origin": "http://evil.example"}),
                                          ("/ws?token=secret", {**HOST, "origin": f"http://localhost:{PORT}"}),
                                          ("/ws?token=secret", HOST), ("/ws?token=secret", {**ORIGIN, "host": "evil:1"})])
def test_websockets_need_the_token_and_the_page_origin(client, url, headers):
    with connect(client) as ws:                          # the right ones pass
        assert json.loads(ws.receive_text())["type"] == "scene"
    with pytest.raises(WebSocketDisconnect):
        with client.websocket_connect(url, headers=headers) as ws:
            ws.receive_text()


# --- the page's messages --------------------------------------------------------------

def test_a_control_changes_the_image_and_a_bad_value_changes_nothing(client):
    with connect(client) as ws:
        page = Page(ws)
        scene, _ = page.receive()
        assert scene["type"] == "scene" and scene["presets"] and "render.shading" in [c["name"] for c in scene["controls"]]
        first, data, _ = page.until("frame", idle=True)
        assert first["mode"] == "exact" and first["mime"] == "image/png"
        page.send(type="set", key="objects[0].material.shininess", value=3, mode="interactive")
        frame, _, seen = page.until("frame")
        assert seen[0][0]["type"] == "ok" and frame["mode"] == "interactive" and frame["mime"] == "image/jpeg"
        page.send(type="render", mode="exact")
        _, changed, _ = page.until("frame", idle=True)
        assert not np.array_equal(png(changed), png(data))
        page.send(type="set", key="objects[0].material.shininess", value=-1, mode="exact")
        error, _, _ = page.until("error", idle=True)
        assert error["key"] == "objects[0].material.shininess" and "must be >= 0, got -1" in error["message"]
        page.send(type="set", key="lights[1].cutoff", value=120)
        error, _, _ = page.until("error")
        assert "unknown key 'cutoff'" in error["message"]
    saved = tomllib.loads(client.get("/scene.toml?token=secret&page=p1").text)
    assert saved["objects"][0]["material"]["shininess"] == 3.0


def test_the_saved_scene_gives_the_shown_exact_frame_bit_for_bit(client, tmp_path):
    with connect(client) as ws:
        page = Page(ws)
        page.until("frame", idle=True)
        for key, value in [("render.shading", "gouraud"), ("lights[1].position[0]", -1.5),
                           ("objects[0].material.diffuse", [0.2, 0.5, 0.9]), ("render.samples", 4)]:
            page.send(type="set", key=key, value=value, mode="exact")
        page.send(type="orbit", dx=40, dy=-15, mode="exact")
        _, shown, _ = page.until("frame", idle=True)
    text = client.get("/scene.toml?token=secret&page=p1").text
    (tmp_path / "saved.toml").write_text(text)
    from ombrage.cli import main
    assert main(["render", str(tmp_path / "saved.toml"), "-o", str(tmp_path / "out.png")]) == 0
    assert np.array_equal(png(shown), np.asarray(Image.open(tmp_path / "out.png").convert("RGB")))


def test_pixels8_is_write_images_png(tmp_path):
    rng = np.random.default_rng(0)
    values = rng.uniform(-0.2, 1.2, (16, 16, 3)).astype(np.float32)
    for encoding in ("linear", "srgb"):
        ombrage.io.images.write_image(tmp_path / "x.png", values, encoding)
        assert np.array_equal(frames.pixels8(values, encoding), np.asarray(Image.open(tmp_path / "x.png")))


def test_latest_wins_a_burst_of_fifty_costs_a_few_frames(client, monkeypatch):
    from ombrage.explore.session import Job

    run = Job.run
    monkeypatch.setattr(Job, "run", lambda job: (time.sleep(0.3), run(job))[1])     # a slow render
    with connect(client) as ws:
        page = Page(ws)
        page.until("frame", idle=True)
        for k in range(50):
            page.send(type="set", key="objects[0].material.shininess", value=k + 1, mode="interactive")
        page.send(type="render", mode="exact")
        last, _, seen = page.until("frame", idle=True)
        shown = [m for m, d in seen if m["type"] == "frame"]
        assert len(shown) <= 3, [m["mode"] for m in shown]           # not fifty
        assert last["version"] == 50 and last["mode"] == "exact"
    assert tomllib.loads(client.get("/scene.toml?token=secret&page=p1").text)["objects"][0]["material"]["shininess"] == 50


def test_malformed_and_oversized_messages_are_refused_and_the_page_goes_on(client):
    with connect(client) as ws:
        page = Page(ws)
        page.until("frame", idle=True)
        for text in ("{not json", "[1, 2]", json.dumps({"type": "launch"}), json.dumps({"type": "zoom", "factor": 0}),
                     json.dumps({"type": "set", "key": 3}), "x" * (MAX_MESSAGE + 1)):
            ws.send_text(text)
            message, _ = page.receive()
            assert message["type"] == "error" and message["key"] == "message"
        page.send(type="set", key="render.shading", value="flat", mode="exact")
        frame, _, _ = page.until("frame", idle=True)
        assert frame["mode"] == "exact"


def test_no_file_outside_the_scenes_folder_is_read(client, explorer):
    with connect(client) as ws:
        page = Page(ws)
        page.until("frame", idle=True)
        for path in ("../../../../../../etc/passwd", "/etc/passwd", "../meshes/spot_texture.png"):
            page.send(type="set", key="objects[0].material.texture", value=path, mode="exact")
            error, _, _ = page.until("error")
            assert "outside the scene's folder" in error["message"]
        page.send(type="set", key="objects[0].mesh", value="../../../etc/hosts", mode="exact")
        error, _, _ = page.until("error")
        assert "outside the scene's folder" in error["message"]
        page.send(type="set", key="objects[0].material.texture", value='{"checker": 6}', mode="exact")
        page.until("frame", idle=True)


def test_orbit_zoom_displays_compare_explain_presets_and_lights(client, explorer):
    with connect(client) as ws:
        page = Page(ws)
        scene, _ = page.receive()
        page.until("frame", idle=True)
        cam = explorer.scene.camera
        distance = np.linalg.norm(np.subtract(cam.position, cam.target))
        page.send(type="orbit", dx=30, dy=10, mode="interactive")
        values, _, _ = page.until("values")
        moved = values["values"]["camera.position"]
        assert np.isclose(np.linalg.norm(np.subtract(moved, cam.target)), distance) and moved != list(cam.position)
        page.send(type="zoom", factor=0.5, mode="exact")
        values, _, _ = page.until("values")
        assert np.isclose(np.linalg.norm(np.subtract(values["values"]["camera.position"], cam.target)), distance / 2)
        page.until("frame", idle=True)
        for display in frames.DISPLAYS:
            page.send(type="display", value=display)
            frame, data, _ = page.until("frame", idle=True)
            assert frame["display"] == display and png(data).shape == (60, 80, 3)
        page.send(type="display", value="color")
        page.send(type="compare", key="render.shading", values=["flat", "gouraud", "phong"])
        frame, data, _ = page.until("frame", idle=True)
        assert frame["width"] == 3 * 80 + 2 * frames.GAP and len(frame["labels"]) == 3
        page.send(type="explain", x=80 + frames.GAP + 40, y=30)
        explained, _, _ = page.until("explain", idle=True)
        assert explained["panel"] == "render.shading = gouraud"
        assert explained["record"]["surface"]["shading"] == "gouraud"
        assert explained["record"]["color"] == [c / 1 for c in explained["record"]["color"]]
        page.send(type="compare", key=None)
        _, shown, _ = page.until("frame", idle=True)
        page.send(type="explain", x=40, y=30)
        explained, _, _ = page.until("explain", idle=True)
        assert np.array_equal(np.floor(np.clip(explained["record"]["color"], 0, 1) * 255 + 0.5).astype(np.uint8),
                              png(shown)[30, 40])
        page.send(type="add_light", light="spot")
        described, _, _ = page.until("scene")
        assert any(c["name"] == "lights[2].cutoff" for c in described["controls"])
        page.send(type="remove_light", index=2)
        described, _, _ = page.until("scene")
        assert not any(c["name"].startswith("lights[2]") for c in described["controls"])
        page.send(type="preset", name=scene["presets"][0])
        described, _, _ = page.until("scene")
        assert described["name"] == scene["presets"][0]
        page.until("frame", idle=True)


def test_a_page_that_leaves_mid_frame_costs_nothing(client):
    with connect(client, page="gone") as ws:
        Page(ws).send(type="render", mode="exact")
    with connect(client, page="next") as ws:
        frame, _, _ = Page(ws).until("frame", idle=True)
        assert frame["mode"] == "exact"


# --- the command line -------------------------------------------------------------------

def test_the_command_prints_its_url_first_serves_and_stops_on_ctrl_c():
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "ombrage", "explore", str(ROOT / "examples" / "spot.toml"),
                             "--port", "0", "--no-browser"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:") and "/?token=" in url
        for _ in range(100):
            try:
                with urllib.request.urlopen(url, timeout=5) as response:
                    assert response.status == 200
                break
            except OSError:
                time.sleep(0.1)
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(url.split("?")[0], timeout=5)
        assert refused.value.code == 403
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0
    finally:
        proc.kill()
        proc.wait()


def test_the_command_with_a_bad_scene_is_one_line_and_status_2(tmp_path, capsys):
    from ombrage.cli import main

    (tmp_path / "bad.toml").write_text("[render]\nshading = 'glossy'\n")
    assert main(["explore", str(tmp_path / "bad.toml"), "--no-browser"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "render.shading" in err[0]


def test_in_jupyter_explore_serves_on_a_thread_and_shows_an_iframe():
    running = ombrage.explore(load(figures_folder() / "fig08_n_020.toml"))
    try:
        assert f'<iframe src="{running.url}"'.replace("&", "&amp;") in running._repr_html_()
        with urllib.request.urlopen(running.url, timeout=10) as response:
            assert response.status == 200 and b'id="view"' in response.read()
    finally:
        running.stop()
    assert not running.thread.is_alive()
