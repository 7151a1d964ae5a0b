"""The explorer in a real browser: Playwright driving Debian's Chromium (headless).

Skipped, with the reason, where /usr/bin/chromium or the playwright package is missing
(.ci/run installs both). The screenshots go to docs/explorer*.png.
"""

import base64
import io
import os
import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import ombrage

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

playwright_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")
pytest.importorskip("starlette", reason="the explore extra (starlette, uvicorn) is not installed")
pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium (apt-get install chromium)")]


def load(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ombrage.load_scene(path)


@pytest.fixture(scope="module")
def browser():
    with playwright_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


@pytest.fixture()
def running():
    scene = load(ROOT / "examples" / "spot.toml")
    scene.render.width, scene.render.height, scene.render.samples = 320, 240, 1
    server = ombrage.explore(scene)
    yield server
    server.stop()


@pytest.fixture()
def page(browser, running):
    page = browser.new_page(viewport={"width": 1280, "height": 860}, accept_downloads=True)
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(running.url)
    wait_idle(page, 0)
    yield page
    assert not errors, errors
    page.close()


def frames(page) -> int:
    return int(page.get_attribute("#view", "data-frame"))


def wait_idle(page, after: int, timeout=60000):
    """Until #view has shown more than ``after`` frames and is idle (the exact frame shown)."""
    page.wait_for_function(f"() => {{ const v = document.getElementById('view'); "
                           f"return v.dataset.state === 'idle' && Number(v.dataset.frame) > {after}; }}",
                           timeout=timeout)
    return frames(page)


def shown(page) -> tuple:
    """(bytes, MIME type) of the image #view shows."""
    data = page.evaluate("""async () => {
        const blob = await (await fetch(document.getElementById('view').src)).blob();
        const bytes = new Uint8Array(await blob.arrayBuffer());
        let text = ''; for (const b of bytes) text += String.fromCharCode(b);
        return [btoa(text), blob.type];
    }""")
    return base64.b64decode(data[0]), data[1]


def pixels(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def type_in(page, name: str, value) -> None:
    box = page.locator(f'input[type=number][name="{name}"]')
    box.fill(str(value))
    box.press("Enter")


def test_a_control_changes_the_image(page):
    before, mime = shown(page)
    assert mime == "image/png"
    n = frames(page)
    type_in(page, "objects[0].material.shininess", 2)
    wait_idle(page, n)
    after, _ = shown(page)
    assert not np.array_equal(pixels(before), pixels(after))
    slider = page.locator('input[type=range][name="lights[1].intensity"]')
    n = frames(page)
    slider.focus()
    for _ in range(5):
        slider.press("ArrowRight")
    wait_idle(page, n)
    assert page.locator('input[type=number][name="lights[1].intensity"]').input_value() != "1.1"


def test_the_saved_scene_gives_the_shown_frame_bit_for_bit(page, tmp_path):
    n = frames(page)
    page.select_option('select[name="render.shading"]', label="gouraud")
    n = wait_idle(page, n)
    type_in(page, "lights[1].position[0]", -1.25)
    wait_idle(page, n)
    data, mime = shown(page)
    assert mime == "image/png"
    with page.expect_download() as download:
        page.click("#save")
    download.value.save_as(tmp_path / "saved.toml")
    from ombrage.cli import main
    assert main(["render", str(tmp_path / "saved.toml"), "-o", str(tmp_path / "out.png")]) == 0
    assert np.array_equal(pixels(data), np.asarray(Image.open(tmp_path / "out.png").convert("RGB")))


def test_orbit_and_zoom(page):
    position = lambda: np.array([float(page.locator(f'input[type=number][name="camera.position[{k}]"]')  # noqa: E731
                                       .input_value()) for k in range(3)])
    start, (image, _) = position(), shown(page)
    box = page.locator("#view").bounding_box()
    n = frames(page)
    page.mouse.move(box["x"] + 100, box["y"] + 100)
    page.mouse.down()
    for k in range(10):
        page.mouse.move(box["x"] + 100 + 8 * k, box["y"] + 100 + 2 * k)
    page.mouse.up()
    n = wait_idle(page, n)
    orbited = position()
    target = np.array([0.0, -0.02, 0.0])                  # spot.toml's camera.target
    assert not np.array_equal(orbited, start)
    assert np.linalg.norm(orbited - target) == pytest.approx(np.linalg.norm(start - target), rel=1e-3)  # shown to 4 digits
    page.mouse.move(box["x"] + 150, box["y"] + 120)
    page.mouse.wheel(0, -300)                               # the wheel up: nearer
    n = wait_idle(page, n)
    nearer = position()
    assert np.linalg.norm(nearer - target) < np.linalg.norm(orbited - target)
    page.mouse.wheel(0, 200)                                # down: farther
    wait_idle(page, n)
    assert np.linalg.norm(position() - target) > np.linalg.norm(nearer - target)
    assert not np.array_equal(pixels(shown(page)[0]), pixels(image))


def test_every_display_mode(page, running):
    from ombrage.explore.frames import display_pixels

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        frame = ombrage.render(running.explorer.scene, aovs=("normal", "emission", "ambient", "diffuse", "specular"))
    seen = {}
    for display in ("color", "depth", "normal", "emission", "ambient", "diffuse", "specular"):
        n = frames(page)
        page.select_option("#display", display)
        if display != "color":
            wait_idle(page, n)
        assert page.get_attribute("#view", "data-display") == display
        seen[display] = pixels(shown(page)[0])
        assert np.array_equal(seen[display], display_pixels(frame, display)), display   # as ombrage render --aov
    assert len({v.tobytes() for v in seen.values()}) == len(seen)


def test_explain_a_pixel(page, tmp_path):
    data, _ = shown(page)
    box = page.locator("#view").bounding_box()
    page.mouse.click(box["x"] + 160, box["y"] + 120)
    page.wait_for_selector("#explain pre")
    text = page.inner_text("#explain")
    for word in ("N.L", "F_a(d)", "specular", "clamp", "spot (objects[0])"):
        assert word in text
    x, y = int(page.get_attribute("#explain", "data-x")), int(page.get_attribute("#explain", "data-y"))
    assert (x, y) == (160, 120)
    color = np.array(eval(page.get_attribute("#explain", "data-color")))     # a JSON list of numbers
    assert np.array_equal(np.floor(color * 255 + 0.5).astype(np.uint8), pixels(data)[y, x])
    shots = DOCS if os.environ.get("OMBRAGE_DOC_SCREENSHOTS") else tmp_path      # a test run leaves the clone as it is
    page.screenshot(path=str(shots / "explorer-explain.png"), full_page=True)


def test_a_bad_value_shows_the_message_and_keeps_the_image(page):
    image, n = shown(page)[0], frames(page)
    type_in(page, "objects[0].material.shininess", -1)
    error = page.locator('.error[data-for="objects[0].material.shininess"]')
    error.wait_for()
    page.wait_for_function("() => document.querySelector('.error[data-for=\"objects[0].material.shininess\"]')"
                           ".textContent.length > 0")
    assert "must be >= 0, got -1" in error.inner_text()
    page.select_option('select[name="lights[1].type"]', label="spot")
    n2 = wait_idle(page, n)
    type_in(page, "lights[1].cutoff", 120)
    page.wait_for_function("() => document.querySelector('.error[data-for=\"lights[1].cutoff\"]')"
                           ".textContent.length > 0")
    assert "must be in [0, 90] degrees" in page.inner_text('.error[data-for="lights[1].cutoff"]')
    assert frames(page) == n2
    assert image is not None


def test_the_token(browser, running):
    page = browser.new_page()
    response = page.goto(running.url.split("?")[0])
    assert response.status == 403
    response = page.goto(running.url.replace("token=", "token=x"))
    assert response.status == 403
    page.close()


def test_latest_wins_under_a_burst_of_events(page):
    n = frames(page)
    count = page.evaluate("""async () => {
        const slider = document.querySelector('input[type=range][name="objects[0].material.shininess"]');
        for (let k = 1; k <= 50; k++) {
            slider.value = String(k * 2);
            slider.dispatchEvent(new Event('input'));
        }
        slider.dispatchEvent(new Event('change'));
        return 51;
    }""")
    assert count == 51
    after = wait_idle(page, n)
    assert after - n <= 6                                   # a few frames, not fifty-one
    assert page.locator('input[type=number][name="objects[0].material.shininess"]').input_value() == "100"


def test_compare_presets_and_screenshots(page, tmp_path):
    # the docs' pictures are refreshed on request only: a test run leaves the clone unchanged
    shots = DOCS if os.environ.get("OMBRAGE_DOC_SCREENSHOTS") else tmp_path
    page.screenshot(path=str(shots / "explorer.png"))
    n = frames(page)
    page.select_option("#compare-key", "render.shading")
    n = wait_idle(page, n)
    assert page.get_attribute("#view", "data-panels") == "3"
    assert page.inner_text("#compare-labels").count("render.shading") == 3
    page.screenshot(path=str(shots / "explorer-compare.png"))
    page.select_option("#compare-key", "")
    n = wait_idle(page, n)
    page.select_option("#presets", "fig08_n_020")
    wait_idle(page, n)
    assert "fig08_n_020" in page.inner_text("#source")
    assert page.locator('input[type=number][name="objects[0].material.shininess"]').input_value() == "20"
