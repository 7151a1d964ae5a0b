"""The explorer's latency: from an input event in the browser to the new image shown.

    python benchmarks/explore_latency.py [--mesh PATH] [--rounds 40]

Serves the Stanford bunny (a bare mesh: 640x480, default lights, Phong shading) with
``ombrage.explore``, drives Debian's Chromium (headless) with Playwright, and times, in
the page, ``performance.now()`` from dispatching the slider's event to the frame after
the new image has loaded (its ``load`` event, then one animation frame: painted):
an ``input`` event gives the interactive frame (320x240 JPEG, no supersampling), a
``change`` event the exact frame (640x480 PNG). Prints the median and p95 of each.
Targets (issue 17): interactive frame under 60 ms median, under 100 ms p95.
"""

from __future__ import annotations

import argparse
import json
import statistics
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUNNY = ROOT.parent / "shared" / "data" / "meshes" / "stanford-bunny.obj"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]

ONE_ROUND = """async ([name, value, kind]) => {
    const view = document.getElementById('view');
    const slider = document.querySelector(`input[type=range][name="${name}"]`);
    const shown = new Promise((resolve) => {
        const seen = Number(view.dataset.frame);
        const check = () => Number(view.dataset.frame) > seen ? requestAnimationFrame(() => resolve(performance.now()))
                                                             : setTimeout(check, 0);
        view.addEventListener('load', () => setTimeout(check, 0), { once: true });
    });
    slider.value = String(value);
    const start = performance.now();
    slider.dispatchEvent(new Event(kind));
    const end = await shown;
    return [end - start, view.dataset.mode, window.ombrageFrameArrived - start, end - window.ombrageFrameArrived,
            window.ombrageLastHeader.server_ms];
}"""


def percentile(values, q):
    ordered = sorted(values)
    k = (len(ordered) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (k - lo)


def measure(page, kind: str, rounds: int, key: str) -> list:
    times, arrived, after, server = [], [], [], []
    for k in range(rounds):
        ms, mode, to_arrival, to_shown, server_ms = page.evaluate(ONE_ROUND, [key, 10 + (k % 2) * 30 + k * 0.01, kind])
        assert mode == ("interactive" if kind == "input" else "exact"), mode
        times.append(ms)
        arrived.append(to_arrival)
        after.append(to_shown)
        server.append(server_ms)
    return times, arrived, after, server


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default=str(BUNNY))
    parser.add_argument("--rounds", type=int, default=40)
    parser.add_argument("--json", help="also write the numbers to this file")
    args = parser.parse_args()

    from playwright.sync_api import sync_playwright

    import ombrage

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = ombrage.load_scene(args.mesh)
        ombrage.render(scene)                                       # compile the kernels first
    server = ombrage.explore(scene)
    key = "objects[0].material.shininess"
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(server.url)
            page.wait_for_function("() => document.getElementById('view').dataset.state === 'idle'", timeout=120000)
            measure(page, "input", 5, key)                          # warm up both paths
            measure(page, "change", 3, key)
            results = {}
            for kind, label in (("input", "interactive"), ("change", "exact")):
                times, arrived, after, rendering = measure(page, kind, args.rounds, key)
                results[label] = {"median_ms": statistics.median(times), "p95_ms": percentile(times, 0.95),
                                  "min_ms": min(times), "rounds": len(times),
                                  "to_arrival_median_ms": statistics.median(arrived),
                                  "arrival_to_shown_median_ms": statistics.median(after),
                                  "server_render_median_ms": statistics.median(rendering)}
            browser.close()
    finally:
        server.stop()
    w, h = scene.render.width, scene.render.height
    print(f"{Path(args.mesh).name} {w}x{h}, {len(scene.objects[0].mesh.faces)} faces, key {key}")
    for label, r in results.items():
        print(f"  {label:12s} median {r['median_ms']:6.1f} ms   p95 {r['p95_ms']:6.1f} ms   "
              f"min {r['min_ms']:6.1f} ms   ({r['rounds']} rounds; median event -> frame received "
              f"{r['to_arrival_median_ms']:.1f} ms, of which the render and encoding "
              f"{r['server_render_median_ms']:.1f} ms; "
              f"received -> shown {r['arrival_to_shown_median_ms']:.1f} ms)")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
