"""Tests on a real Dask cluster: a scheduler and two worker processes on 127.0.0.1,
started as a user starts them (``dask scheduler``, ``dask worker``), without a nanny (a
killed worker stays dead). Every frame is compared with a serial render, bit for bit."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

from ombrage import animation as A  # noqa: E402
from ombrage import jobs  # noqa: E402
from ombrage.cli import main  # noqa: E402
from ombrage.jobs.writer import MANIFEST  # noqa: E402

pytestmark = pytest.mark.cluster

ROOT = Path(__file__).resolve().parents[1]
SPOT = ROOT / "examples" / "meshes" / "spot.obj"

SCENE = """
[render]
width = 96
height = 72

[camera]
position = [0.0, 0.3, 2.2]
target = [0.0, 0.0, 0.0]

[[lights]]
type = "ambient"
intensity = 0.2

[[lights]]
type = "point"
position = [2.0, 2.0, 3.0]

[[lights]]
type = "directional"
direction = [1.0, 0.0, -1.0]
intensity = 0.0

[[objects]]
mesh = "meshes/spot.obj"
fit = true
rotate = [0.0, 180.0, 0.0]
[objects.material]
texture = "meshes/spot_texture.png"

[animation]
frames = 24
fps = 24.0

[[animation.tracks]]
key = "lights[1].position[0]"
frames = [0, 23]
values = [-3.0, 3.0]

[animation.orbit]
degrees = 90.0
"""


def scheduler_address(file: Path, timeout: float = 60) -> str:
    """The address in the scheduler's file, once it is there and whole."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            return json.loads(file.read_text())["address"]
        except (OSError, ValueError, KeyError):
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


class Cluster:
    """``dask scheduler`` and ``dask worker`` processes on 127.0.0.1 (stopped by ``close``)."""

    def __init__(self, folder: Path, workers: int = 2) -> None:
        self.file = folder / "scheduler.json"
        env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMBRAGE_THREADS": "1"}
        dask = [sys.executable, "-m", "dask"]
        self.scheduler = subprocess.Popen(dask + ["scheduler", "--host", "127.0.0.1", "--port", "0",
                                                  "--no-dashboard", "--scheduler-file", str(self.file)],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        self.address = scheduler_address(self.file)
        self.workers = [subprocess.Popen(dask + ["worker", self.address, "--nthreads", "1", "--no-nanny",
                                                 "--no-dashboard", "--host", "127.0.0.1"],
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
                        for _ in range(workers)]
        with distributed.Client(self.address, timeout=60) as client:
            client.wait_for_workers(workers, timeout=120)

    def close(self) -> None:
        for process in self.workers + [self.scheduler]:
            if process.poll() is None:
                process.terminate()
        for process in self.workers + [self.scheduler]:
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    folder = tmp_path_factory.mktemp("project")
    (folder / "meshes").mkdir()
    for name in ("spot.obj", "spot_texture.png"):
        (folder / "meshes" / name).write_bytes((SPOT.parent / name).read_bytes())
    path = folder / "anim.toml"
    path.write_text(SCENE, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def serial(project, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    anim = A.load(project)
    assert anim.scene.objects[0].material.texture is not None          # the texture is part of what is shipped
    jobs.run(jobs.animation_job(anim, 0, anim.frames), out)
    frames = {p.name: p.read_bytes() for p in sorted(out.glob("0*.png"))}
    assert len(frames) == 24 and len(set(frames.values())) == 24
    return frames


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("cluster"))
    yield c
    c.close()


def frames_of(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("0*.png"))}


def test_through_a_scheduler_every_frame_is_the_serial_one(tmp_path, project, serial, cluster, capsys):
    out = tmp_path / "frames"
    assert main(["animate", str(project), "-o", f"{out}/", "--scheduler", cluster.address]) == 0
    assert capsys.readouterr().err == ""
    assert frames_of(out) == serial


def test_the_scheduler_from_the_environment(tmp_path, project, serial, cluster, capsys, monkeypatch):
    monkeypatch.setenv("OMBRAGE_SCHEDULER", cluster.address)
    out = tmp_path / "part"
    assert main(["animate", str(project), "-o", f"{out}/", "--frames", "20:24"]) == 0
    assert frames_of(out) == {n: serial[n] for n in ("0020.png", "0021.png", "0022.png", "0023.png")}


def test_a_local_cluster_of_two_workers(tmp_path, project, serial, capsys):
    out = tmp_path / "frames"
    assert main(["animate", str(project), "-o", f"{out}/", "--workers", "2", "--frames", "0:6"]) == 0
    assert frames_of(out) == {n: serial[n] for n in list(serial)[:6]}


def test_thumbnails_on_the_cluster(tmp_path, project, cluster, capsys):
    scene = project.parent / "still.toml"
    scene.write_text(SCENE.split("[animation]")[0])
    mesh = tmp_path / "tri.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    here, there = tmp_path / "here", tmp_path / "there"
    assert main(["render", str(scene), str(mesh), "-o", f"{here}/"]) == 0
    assert main(["render", str(scene), str(mesh), "-o", f"{there}/", "--scheduler", cluster.address]) == 0
    assert frames_of(here) == {} and sorted(p.name for p in there.glob("*.png")) == ["still.png", "tri.png"]
    assert {p.name: p.read_bytes() for p in here.glob("*.png")} == {p.name: p.read_bytes() for p in there.glob("*.png")}


def test_a_scene_error_is_reported_once_with_its_frame_and_stops_the_job(tmp_path, project, cluster, capsys):
    bad = project.parent / "bad.toml"                  # frame 10: a directional light of no direction
    bad.write_text(SCENE.replace("degrees = 90.0", "degrees = 90.0\n\n[[animation.tracks]]\nkey = "
                                 "\"lights[2].direction\"\nframes = [0, 20]\nvalues = [[1.0, 0.0, -1.0], "
                                 "[-1.0, 0.0, 1.0]]"))
    out = tmp_path / "frames"
    status = main(["animate", str(bad), "-o", f"{out}/", "--scheduler", cluster.address])
    err = capsys.readouterr().err
    assert status == 2
    assert err == f"error: {bad}: frame 10: lights[2].direction: must not be the zero vector\n"
    written = frames_of(out)
    assert "0010.png" not in written and len(written) < 24                 # the job stopped
    job = jobs.animation_job(A.load(bad), 0, 24)                           # what was written is right
    job.tasks = [t for t in job.tasks if t.name in written]
    jobs.run(job, tmp_path / "serial_bad")
    assert frames_of(tmp_path / "serial_bad") == written


def test_a_worker_killed_mid_frame_loses_nothing(tmp_path, project, serial):
    """SIGKILL a worker that is rendering a frame, part-way through the job: its frames are
    rendered again on the other, every frame is written once, each the serial one."""
    (tmp_path / "cluster").mkdir()
    own = Cluster(tmp_path / "cluster")
    try:
        client = distributed.Client(own.address, timeout=60)
        pids = client.run(os.getpid)
        killed = []
        written = []

        def done(task):
            written.append(task.index)
            if len(written) == 3:
                busy = [addr for addr, keys in client.processing().items() if keys]
                assert busy, "no worker is rendering: the kill would not be mid-frame"
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed.append(busy[0])

        anim = A.load(project)
        out = tmp_path / "frames"
        summary = jobs.run(jobs.animation_job(anim, 0, anim.frames), out, scheduler=own.address, done=done)
        assert killed and summary == jobs.Summary(24, 0, 24)
        assert sorted(written) == list(range(24))                           # each frame written once
        assert frames_of(out) == serial
        lines = (out / MANIFEST).read_text().splitlines()
        assert len(lines) == 24 and len({json.loads(line)["file"] for line in lines}) == 24
        assert len(client.scheduler_info()["workers"]) == 1                  # it did die, and stayed dead
        client.close()
    finally:
        own.close()
