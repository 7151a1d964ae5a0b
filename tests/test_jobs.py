"""Tests of ombrage.jobs and the commands that render many images (in this process):
atomic, resumable frames checked by digest, outputs (.gif, .mp4, a folder), --frames,
thumbnails of many inputs, progress bars and notices, and one-line errors."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ombrage import animation as A
from ombrage import cli_animate, jobs
from ombrage.cli import main
from ombrage.errors import SceneError
from ombrage.jobs.render import WorkerScenes
from ombrage.jobs.writer import MANIFEST, FolderWriter

ROOT = Path(__file__).resolve().parents[1]
SPOT = ROOT / "examples" / "spot.toml"
MESHES = ROOT.parent / "shared" / "data" / "meshes"

SCENE = """
[render]
width = 40
height = 30
background = [0.1, 0.1, 0.2]

[camera]
position = [0.0, 0.0, 3.0]
fov_y = 30.0

[[lights]]
type = "ambient"
intensity = 0.2

[[lights]]
type = "point"
position = [2.0, 2.0, 3.0]

[[objects]]
primitive = "plane"
size = 1.2
[objects.material]
texture = "tex.png"
specular = 0.4

[animation]
frames = 10
fps = 10.0

[[animation.tracks]]
key = "objects[0].material.shininess"
frames = [0, 5]
values = [4.0, 60.0]
interpolation = "step"

[[animation.tracks]]
key = "lights[1].position[0]"
frames = [0, 9]
values = [-2.0, 2.0]
"""


def make_scene(folder: Path, text: str = SCENE, seed: int = 0) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    Image.fromarray(rng.integers(0, 255, (8, 8, 3), dtype=np.uint8)).save(folder / "tex.png")
    path = folder / "anim.toml"
    path.write_text(text, encoding="utf-8")
    return path


def cli(capsys, *argv) -> tuple[int, str]:
    status = main([str(a) for a in argv])
    return status, capsys.readouterr().err


def frames_of(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("[0-9]*.png"))}


@pytest.fixture
def scene(tmp_path):
    return make_scene(tmp_path / "project")


@pytest.fixture
def serial(tmp_path, scene, capsys):
    out = tmp_path / "serial"
    assert cli(capsys, "animate", scene, "-o", f"{out}/") == (0, "")
    return frames_of(out)


# ---------------------------------------------------------------- a folder of frames

def test_animate_writes_numbered_frames_and_a_manifest(tmp_path, scene, serial):
    assert list(serial) == [f"{k:04d}.png" for k in range(10)]
    assert len(set(serial.values())) == 10
    lines = [json.loads(line) for line in (tmp_path / "serial" / MANIFEST).read_text().splitlines()]
    assert [line["file"] for line in lines] == list(serial)
    assert not list((tmp_path / "serial").glob(".*.part"))


def test_a_second_run_renders_nothing(tmp_path, scene, serial):
    anim = A.load(scene)
    job = jobs.animation_job(anim, 0, anim.frames)
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "serial").glob("*.png")}
    summary = jobs.run(job, tmp_path / "serial")
    assert summary == jobs.Summary(10, 10, 0)
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "serial").glob("*.png")} == before


def test_resume_after_an_interruption_renders_only_the_rest(tmp_path, scene, serial):
    anim = A.load(scene)
    job = jobs.animation_job(anim, 0, anim.frames)
    written = []

    def stop_after_three(task):
        written.append(task.index)
        if len(written) == 3:
            raise KeyboardInterrupt

    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        jobs.run(job, out, done=stop_after_three)
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "0000.png", "0001.png", "0002.png"]
    again = []
    summary = jobs.run(job, out, done=lambda task: again.append(task.index))
    assert summary == jobs.Summary(10, 3, 7) and again == list(range(3, 10))
    assert frames_of(out) == serial


def test_interrupting_the_command_keeps_the_frames_and_says_so(tmp_path, scene, serial):
    """A real process stopped by SIGTERM mid-job: status 130, one line saying what is kept,
    no temporary file; the same command then finishes, and the frames are the serial ones."""
    slow = SCENE.replace("width = 40\nheight = 30", "width = 400\nheight = 300").replace("frames = 10\n",
                                                                                        "frames = 40\n")
    path = make_scene(tmp_path / "slow", slow)
    out = tmp_path / "slow_frames"
    command = [sys.executable, "-m", "ombrage", "animate", str(path), "-o", f"{out}/", "--threads", "1"]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(list(out.glob("0*.png"))) < 2 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    err = process.communicate(timeout=60)[1]
    kept = len(list(out.glob("0*.png")))
    assert process.returncode == 130, err
    assert 2 <= kept < 40
    assert err.splitlines() == [f"error: interrupted; {kept} of 40 frames are written in {out}: the same command "
                                "renders the rest"], err
    assert not list(out.glob(".*.part"))
    done = subprocess.run(command + ["--quiet"], capture_output=True, text=True, timeout=300)
    assert (done.returncode, done.stderr) == (0, "")
    fresh = tmp_path / "fresh"
    subprocess.run(command[:6] + [f"{fresh}/", "--frames", "0:40"], check=True, timeout=300)
    assert frames_of(out) == frames_of(fresh) and len(frames_of(out)) == 40


def test_a_change_renders_again_only_the_frames_it_changes(tmp_path, scene, serial, capsys):
    anim = A.load(scene)
    edited = SCENE.replace("values = [4.0, 60.0]", "values = [4.0, 90.0]")      # frames 5-9 only (a step)
    scene.write_text(edited)
    job = jobs.animation_job(A.load(scene), 0, anim.frames)
    summary = jobs.run(job, tmp_path / "serial")
    assert summary == jobs.Summary(10, 5, 5)
    after = frames_of(tmp_path / "serial")
    assert [after[n] == serial[n] for n in serial] == [True] * 5 + [False] * 5
    scene.write_text(edited.replace("fps = 10.0", "fps = 24.0"))                # not in any image
    assert jobs.run(jobs.animation_job(A.load(scene), 0, 10), tmp_path / "serial").kept == 10


def test_a_changed_texture_renders_every_frame_again(tmp_path, scene, serial):
    make_scene(scene.parent, seed=1)                                          # the same scene file, a new tex.png
    summary = jobs.run(jobs.animation_job(A.load(scene), 0, 10), tmp_path / "serial")
    assert summary == jobs.Summary(10, 0, 10)


def test_moving_the_project_keeps_the_frames(tmp_path, scene, serial):
    moved = tmp_path / "elsewhere" / "project"
    moved.parent.mkdir()
    scene.parent.rename(moved)
    assert jobs.run(jobs.animation_job(A.load(moved / "anim.toml"), 0, 10), tmp_path / "serial").kept == 10


def test_a_deleted_frame_is_rendered_again(tmp_path, scene, serial):
    (tmp_path / "serial" / "0004.png").unlink()
    done = []
    jobs.run(jobs.animation_job(A.load(scene), 0, 10), tmp_path / "serial", done=lambda t: done.append(t.index))
    assert done == [4] and frames_of(tmp_path / "serial") == serial


def test_a_file_not_ours_is_never_overwritten(tmp_path, scene, serial, capsys):
    out = tmp_path / "serial"
    (out / "0003.png").write_bytes(b"someone's drawing")
    (out / "0004.png").write_bytes(b"another one")
    status, err = cli(capsys, "animate", scene, "-o", f"{out}/")
    assert status == 2
    assert err == (f"error: {out / '0003.png'}: exists and was not written by ombrage into this folder (and 1 more) "
                   f"(its manifest {MANIFEST} does not list it): remove it or choose another folder\n")
    assert (out / "0003.png").read_bytes() == b"someone's drawing"


def test_a_line_cut_short_in_the_manifest_is_not_trusted(tmp_path, scene, serial):
    manifest = tmp_path / "serial" / MANIFEST
    lines = manifest.read_text().splitlines()
    manifest.write_text("\n".join(lines[:-1] + [lines[-1][:20]]) + "\n")     # a crash while appending 0009's line
    with pytest.raises(SceneError, match="0009.png: exists and was not written by ombrage"):
        jobs.run(jobs.animation_job(A.load(scene), 0, 10), tmp_path / "serial")


def test_two_runs_cannot_write_one_folder(tmp_path, scene):
    with FolderWriter(tmp_path / "out"):
        with pytest.raises(SceneError, match="another ombrage command is writing into this folder"):
            jobs.run(jobs.animation_job(A.load(scene), 0, 10), tmp_path / "out")


def test_frames_a_to_b(tmp_path, scene, serial, capsys):
    out = tmp_path / "part"
    assert cli(capsys, "animate", scene, "-o", f"{out}/", "--frames", "3:6") == (0, "")
    assert frames_of(out) == {n: serial[n] for n in ("0003.png", "0004.png", "0005.png")}
    assert cli(capsys, "animate", scene, "-o", f"{out}/", "--frames", "8") == (0, "")
    assert cli(capsys, "animate", scene, "-o", f"{out}/", "--frames", ":2") == (0, "")
    assert sorted(frames_of(out)) == ["0000.png", "0001.png", "0003.png", "0004.png", "0005.png", "0008.png"]
    assert cli(capsys, "animate", scene, "-o", f"{out}/") == (0, "")          # the other frames: still ours
    assert frames_of(out) == serial


@pytest.mark.parametrize("frames,message", [
    ("3:3", "'3:3' selects no frame (A:B renders A to B-1)"),
    ("5:2", "'5:2' selects no frame (A:B renders A to B-1)"),
    ("0:11", "10 is not a frame of the animation (frames = 10: 0 to 9)"),
    ("10", "10 is not a frame of the animation (frames = 10: 0 to 9)"),
    ("-1:4", "frame numbers start at 0, got -1"),
    ("a:b", "expected A:B, A:, :B or K (frame numbers), got 'a:b'"),
])
def test_bad_frames(tmp_path, scene, capsys, frames, message):
    status, err = cli(capsys, "animate", scene, "-o", f"{tmp_path / 'x'}/", f"--frames={frames}")
    assert status == 2 and err == f"error: --frames: {message}\n"
    assert not (tmp_path / "x").exists()


def test_the_frame_names_grow_with_the_animation():
    assert jobs.frame_name(7, 10) == "0007.png" and jobs.frame_name(7, 10000) == "0007.png"
    assert jobs.frame_name(7, 10001) == "00007.png"


# ---------------------------------------------------------------- videos

def test_a_gif(tmp_path, scene, serial, capsys):
    out = tmp_path / "anim.gif"
    assert cli(capsys, "animate", scene, "-o", out) == (0, "")
    with Image.open(out) as gif:
        assert (gif.n_frames, gif.size, gif.info["duration"], gif.info["loop"]) == (10, (40, 30), 100, 0)
        gif.seek(4)
        shown = np.asarray(gif.convert("RGB"), np.int16)
    with Image.open(tmp_path / "serial" / "0004.png") as png:
        error = np.abs(shown - np.asarray(png.convert("RGB"), np.int16))      # 256 colours a frame, of
    assert error.mean() < 1.5 and error.max() <= 32                           # a noisy texture's thousand
    assert not (tmp_path / ".anim.gif.frames").exists()                     # the frames' folder is gone


def test_an_mp4(tmp_path, scene, capsys):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    odd = SCENE.replace("width = 40\nheight = 30", "width = 41\nheight = 31")
    path = make_scene(tmp_path / "odd", odd)
    out = tmp_path / "anim.mp4"
    assert cli(capsys, "animate", path, "-o", out) == (0, "")
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = list(reader)
    assert meta["size"] == (42, 32) and meta["fps"] == 10 and len(frames) == 10      # padded to even sizes
    first = np.frombuffer(frames[0], np.uint8).reshape(32, 42, 3)[:31, :41].astype(np.int16)
    with Image.open(tmp_path / "odd" / "tex.png"):
        pass
    assert first.mean() > 5                                                   # not a black video


def test_an_existing_video_is_replaced_only_by_a_whole_new_one(tmp_path, scene, capsys):
    out = tmp_path / "anim.gif"
    out.write_bytes(b"old")
    bad = SCENE.replace("values = [-2.0, 2.0]", "values = [-2.0, 2.0]\n[[animation.tracks]]\nkey = 'camera.position'"
                        "\nframes = [0, 8]\nvalues = [[0.0, 0.0, 3.0], [0.0, 0.0, -3.0]]")
    scene.write_text(bad)                                                     # frame 4: the camera on its target
    status, err = cli(capsys, "animate", scene, "-o", out)
    assert status == 2 and err.startswith(f"error: {scene}: frame ") and out.read_bytes() == b"old"
    kept = tmp_path / ".anim.gif.frames"
    assert kept.is_dir() and len(list(kept.glob("0*.png"))) >= 1            # frames written stay (resumable)


@pytest.mark.parametrize("argv,message", [
    (["-o", "{d}/anim.png"], "{d}/anim.png: unknown animation output '.png': write a video (.mp4), a .gif, or a "
                             "folder of PNG frames (end the name with /)"),
    (["-o", "{d}/missing/anim.gif"], "{d}/missing/anim.gif: the output folder '{d}/missing' does not exist"),
    (["-o", "{d}/a.gif", "--bits", "16"], "{d}/a.gif: --bits: --bits 16 and --alpha are for a folder of PNG frames, "
                                          "not a video"),
    (["-o", "{d}/missing/f/"], "{d}/missing/f: the output folder's parent '{d}/missing' does not exist"),
    (["-o", "{d}/f/", "--width", "0"], "argument --width: must be a positive integer, got 0"),
    (["-o", "{d}/f/", "--scheduler", "nowhere"], "--scheduler: expected a scheduler address such as "
                                                 "tcp://HOST:8786, got 'nowhere'"),
    (["-o", "{d}/f/", "--scheduler", "tcp://a:1", "--workers", "2"], "--workers: give --scheduler (a cluster) or "
                                                                    "--workers (a local one), not both"),
])
def test_bad_outputs_are_one_line(tmp_path, scene, capsys, argv, message):
    status, err = cli(capsys, "animate", scene, *[a.format(d=tmp_path) for a in argv])
    assert status == 2 and err.count("\n") == 1 and message.format(d=tmp_path) in err, err


def test_a_frame_never_overwrites_an_input(tmp_path, capsys):
    folder = tmp_path / "p"
    path = make_scene(folder, SCENE.replace('"tex.png"', '"0002.png"'))
    (folder / "tex.png").rename(folder / "0002.png")
    manifest_line = {"file": "0002.png", "task": "x", "image": __import__("hashlib").sha256(
        (folder / "0002.png").read_bytes()).hexdigest()}
    (folder / MANIFEST).write_text(json.dumps(manifest_line) + "\n")         # even one the manifest calls ours
    status, err = cli(capsys, "animate", path, "-o", f"{folder}/")
    assert status == 2 and f"refusing to overwrite {folder / '0002.png'}, an input of the job" in err


# ---------------------------------------------------------------- many inputs, thumbnails

def test_render_many_inputs_into_a_folder(tmp_path, scene, capsys):
    mesh = tmp_path / "tri.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    out = tmp_path / "thumbs"
    assert cli(capsys, "render", mesh, scene, SPOT, "-o", f"{out}/", "--width", "48", "--height", "36") == (0, "")
    assert sorted(p.name for p in out.glob("*.png")) == ["anim.png", "spot.png", "tri.png"]
    for path in (mesh, scene, SPOT):                     # each the image `ombrage render` gives for it alone
        single = tmp_path / f"single_{path.stem}.png"
        assert cli(capsys, "render", path, "-o", single, "--width", "48", "--height", "36") == (0, "")
        assert (out / f"{path.stem}.png").read_bytes() == single.read_bytes(), path.name
    job = jobs.scenes_job([("x.png", A.load(scene).scene)])
    assert len(job.tasks) == 1 and jobs.run(jobs.scenes_job([]), out) == jobs.Summary(0, 0, 0)
    assert cli(capsys, "render", mesh, scene, SPOT, "-o", f"{out}/", "--width", "48", "--height", "36") == (0, "")


def test_render_many_errors(tmp_path, scene, capsys):
    other = tmp_path / "other" / "anim.toml"
    other.parent.mkdir()
    other.write_text(SCENE.replace("tex.png", str(scene.parent / "tex.png")))
    status, err = cli(capsys, "render", scene, other, "-o", f"{tmp_path / 'o'}/")
    assert status == 2 and err == (f"error: {other}: two inputs would both be written as anim.png: {scene} and "
                                   f"{other}\n")
    status, err = cli(capsys, "render", scene, SPOT, "-o", f"{tmp_path / 'o'}/", "--aov", "depth")
    assert status == 2 and err == "error: --aov: --aov works with one input and an image file as -o\n"
    status, err = cli(capsys, "render", scene, "-o", tmp_path / "one.png", "--workers", "2")
    assert status == 2 and err == "error: --workers: Dask renders many images: give several inputs and -o DIR/\n"
    status, err = cli(capsys, "render", scene, tmp_path / "nope.obj", "-o", f"{tmp_path / 'o'}/")
    assert status == 2 and "nope.obj" in err and not (tmp_path / "o").exists()


def test_the_shared_files_of_many_scenes_are_shipped_once(tmp_path, scene):
    second = scene.with_name("second.toml")
    second.write_text(SCENE.replace("size = 1.2", "size = 1.0"))
    job = jobs.scenes_job([("a.png", A.load(scene).scene), ("b.png", A.load(second).scene)])
    assert len(job.bundles) == 2 and len(job.paths) == 1                   # one texture, by its SHA-256
    bundle = next(iter(job.bundles.values()))
    assert bundle.files == (("tex.png", next(iter(job.paths))),) and 'texture = "tex.png"' in bundle.text


# ---------------------------------------------------------------- what a worker does

def test_a_worker_needs_no_shared_file_system(tmp_path, scene, serial):
    """A worker renders from the bundle and the files' bytes alone: the client's files gone."""
    anim = A.load(scene)
    job = jobs.animation_job(anim, 0, anim.frames)
    blobs = {digest: Path(path).read_bytes() for digest, path in job.paths.items()}
    scene.parent.rename(tmp_path / "gone")
    worker = WorkerScenes()
    try:
        bundle = job.bundles[job.tasks[0].scene]
        got = {t.name: worker.render(bundle, blobs, t, job.output, 1) for t in job.tasks}
        assert got == serial
        assert list(worker.scenes) == [bundle.digest]                        # loaded once
    finally:
        worker.close()
    assert not Path(worker.folder).exists()


def test_a_worker_s_errors_name_the_client_s_files(tmp_path, scene):
    anim = A.load(scene)
    job = jobs.animation_job(anim, 0, 1)
    bundle = job.bundles[job.tasks[0].scene]
    corrupt = {digest: b"not a png" for digest in job.paths}
    worker = WorkerScenes()
    try:
        with pytest.raises(Exception) as caught:
            worker.render(bundle, corrupt, job.tasks[0], job.output, 1)
    finally:
        worker.close()
    assert worker.folder not in str(caught.value) and str(scene.parent / "tex.png") in str(caught.value)


# ---------------------------------------------------------------- progress and notices

def test_no_bar_when_stderr_is_not_a_terminal(tmp_path, scene, capsys):
    assert cli(capsys, "animate", scene, "-o", f"{tmp_path / 'f'}/") == (0, "")


def test_a_bar_on_a_terminal_unless_quiet(tmp_path, scene, capsys, monkeypatch):
    monkeypatch.setattr(cli_animate, "_is_terminal", lambda: True)
    status, err = cli(capsys, "animate", scene, "-o", f"{tmp_path / 'f'}/")
    assert status == 0 and "10/10" in err and "frame/s" in err
    status, err = cli(capsys, "animate", scene, "-o", f"{tmp_path / 'g'}/", "--quiet")
    assert (status, err) == (0, "")
    status, err = cli(capsys, "render", scene, SPOT, "-o", f"{tmp_path / 't'}/", "--width", "16", "--height", "12")
    assert status == 0 and "2/2" in err and "image" in err


def test_the_compile_notice_fires_once_on_a_compile_only():
    from numba import njit

    from ombrage.progress import COMPILING, compile_notice

    said = []
    with compile_notice(said.append):
        njit(lambda x: x + 1)(1)
        njit(lambda x: x + 2)(1)
    assert said == [COMPILING]
    with compile_notice(said.append):
        pass                                                                   # nothing compiled: nothing said
    with compile_notice(said.append, enabled=False):
        njit(lambda x: x + 3)(1)
    assert said == [COMPILING]


def test_figures_report_progress(tmp_path):
    from ombrage.gallery import build_gallery

    class Count:
        def start(self, total):
            self.total, self.n = total, 0

        def done(self):
            self.n += 1

    count = Count()
    build_gallery(tmp_path / "g", only=["fig16", "anim_shininess"], width=32, progress=count)
    assert (count.total, count.n) == (2, 2)
    with Image.open(tmp_path / "g" / "anim_shininess.gif") as gif:
        assert gif.n_frames == 48
    page = (tmp_path / "g" / "index.html").read_text()
    assert 'src="anim_shininess.gif"' in page and "ombrage animate scenes/animated/anim_shininess.toml" in page
    assert (tmp_path / "g" / "scenes" / "animated" / "anim_shininess.toml").is_file()


def test_the_gallery_s_animated_scenes_animate(tmp_path, capsys):
    from ombrage.gallery import figures_folder
    from ombrage.gallery.animations import ANIMATIONS, FOLDER

    for animated in ANIMATIONS:
        for stem in animated.scenes:
            path = figures_folder() / FOLDER / f"{stem}.toml"
            out = tmp_path / stem
            assert cli(capsys, "animate", path, "-o", f"{out}/", "--frames", "0:2", "--width", "32",
                       "--height", "24") == (0, "")
            assert len(frames_of(out)) == 2


def test_environment_scheduler_is_used(tmp_path, scene, capsys, monkeypatch):
    monkeypatch.setenv("OMBRAGE_SCHEDULER", "nowhere")
    status, err = cli(capsys, "animate", scene, "-o", f"{tmp_path / 'f'}/")
    assert status == 2 and err == ("error: $OMBRAGE_SCHEDULER: expected a scheduler address such as "
                                   "tcp://HOST:8786, got 'nowhere'\n")
    assert cli(capsys, "animate", scene, "-o", f"{tmp_path / 'f'}/", "--workers", "1", "--frames", "0")[0] == 0


def test_no_dask_is_one_clear_line(tmp_path, scene, capsys, monkeypatch):
    monkeypatch.setattr(jobs, "dask_available", lambda: False)
    status, err = cli(capsys, "animate", scene, "-o", f"{tmp_path / 'f'}/", "--workers", "2")
    assert status == 2
    assert err == 'error: --workers: needs Dask: pip install "ombrage[dask]" (the dask and distributed packages)\n'
    assert not (tmp_path / "f").exists()


@pytest.mark.parametrize("flags", [[], ["--alpha"], ["--bits", "16"]])
def test_every_format_of_a_frame_is_ombrage_render_s(tmp_path, scene, capsys, flags):
    from ombrage.io.scene_writer import write_scene

    out = tmp_path / "f"
    assert cli(capsys, "animate", scene, "-o", f"{out}/", "--frames", "3", *flags) == (0, "")
    still = write_scene(A.load(scene).scene_at(3), scene.with_name("still3.toml"))
    assert cli(capsys, "render", still, "-o", tmp_path / "still3.png", *flags) == (0, "")
    assert (out / "0003.png").read_bytes() == (tmp_path / "still3.png").read_bytes()


def test_a_scene_without_animation_is_one_frame_and_says_so(tmp_path, capsys):
    path = tmp_path / "still.toml"
    path.write_text(SCENE.split("[animation]")[0].replace('texture = "tex.png"', ""))
    status, err = cli(capsys, "animate", path, "-o", f"{tmp_path / 'f'}/")
    assert status == 0 and frames_of(tmp_path / "f").keys() == {"0000.png"}
    assert err == f"warning: {path}: nothing is animated (no [animation] tracks, no orbit): every frame is the still scene\n"


def test_no_imageio_ffmpeg_is_one_clear_line_before_any_frame(tmp_path, scene, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)                 # import fails
    status, err = cli(capsys, "animate", scene, "-o", tmp_path / "a.mp4")
    assert status == 2 and err == (f"error: {tmp_path / 'a.mp4'}: writing .mp4 needs imageio-ffmpeg: pip install "
                                   "\"ombrage[video]\" (or write a .gif or a folder)\n")
    assert list(tmp_path.iterdir()) == [scene.parent]
