"""A job on a Dask distributed cluster (the optional extra: pip install "ombrage[dask]").

The client ships each task what it needs and nothing else: the still scene's ``Bundle``
(a scene file's text and the SHA-256 of each file it reads) and the frame's changes,
small, in the task itself; the bytes of the files, scattered once each (deduplicated by
their SHA-256, copied to every worker: a worker that dies takes no file with it) and
released when no task left needs them. Workers need ombrage installed, not a shared file
system. Each worker rebuilds a still scene once (``WorkerScenes``, through a worker plugin
registered for this job and removed after it), renders one frame at a time with all the
cores it is given, and sends back the file's bytes; the client writes them.

Faults: a worker that dies mid-frame is Dask's to handle: its tasks are run again
elsewhere (the image is the same bit for bit), and each finished task is written once,
by the client. A scene error comes back as a value, is raised once with its frame, and
stops the job (the tasks not finished are cancelled; the files written stay).
"""

from __future__ import annotations

import logging
import os
import uuid
from collections import Counter
from contextlib import contextmanager

from distributed import Client, LocalCluster, as_completed, get_worker
from distributed.diagnostics.plugin import WorkerPlugin

from .. import errors
from .render import WorkerScenes
from .tasks import ClusterError, Job

__all__ = ["connect", "run_on_cluster", "ScenesPlugin", "CONNECT_TIMEOUT_S"]

CONNECT_TIMEOUT_S = 20       # reaching a scheduler (a cluster manager may take longer to start workers)


class ScenesPlugin(WorkerPlugin):
    """Gives each worker a ``WorkerScenes`` for one job (removed with the plugin)."""

    def setup(self, worker) -> None:
        self.scenes = WorkerScenes()

    def teardown(self, worker) -> None:
        self.scenes.close()


def _render_remote(plugin: str, bundle, blobs: dict, task, output, threads):
    """Runs on a worker: ("ok", bytes) or ("error", kind, what, file, where)."""
    scenes = get_worker().plugins[plugin].scenes
    try:
        return ("ok", scenes.render(bundle, blobs, task, output, threads))
    except errors.OmbrageError as error:
        return ("error", type(error).__name__, error.what, error.file, error.where)


@contextmanager
def connect(scheduler: str | None = None, workers: int | None = None):
    """A Client of the scheduler at ``scheduler`` (tcp://HOST:PORT), or of a local cluster of
    ``workers`` processes on this machine (one thread each), closed on exit."""
    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as e:
            raise ClusterError(f"cannot reach the Dask scheduler at {scheduler}: {e}", where="--scheduler") from None
        try:
            yield client
        finally:
            client.close()
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def run_on_cluster(job: Job, todo: list, write, client, threads: int | None = None, done=None) -> None:
    """Renders ``todo`` (tasks of ``job``) on the cluster; ``write(task, data, done)`` for
    each image as it comes back."""
    plugin = f"ombrage-scenes-{uuid.uuid4().hex[:12]}"
    client.register_plugin(ScenesPlugin(), name=plugin)
    ship = _Shipper(client, job, todo)
    window = max(4, 2 * sum(client.nthreads().values()))
    queue = list(reversed(todo))
    running = {}
    futures = as_completed()
    try:
        while queue and len(running) < window:
            _submit(client, plugin, job, queue.pop(), ship, threads, running, futures)
        for future in futures:
            task = running.pop(future.key)[1]
            result = _result(future, task, job)
            write(task, result, done)
            ship.finished(task)
            if queue:
                _submit(client, plugin, job, queue.pop(), ship, threads, running, futures)
    finally:
        if running:
            client.cancel([future for future, _ in running.values()], force=True)
        ship.close()
        try:
            client.unregister_worker_plugin(plugin)
        except Exception:                      # a cluster gone by now has nothing left to remove
            pass


def _submit(client, plugin, job: Job, task, ship, threads, running: dict, futures) -> None:
    bundle = job.bundles[task.scene]
    future = client.submit(_render_remote, plugin, bundle, ship.blobs(bundle), task, job.output, threads,
                           key=f"ombrage-{task.digest[:16]}-{task.index}-{uuid.uuid4().hex[:8]}", pure=False)
    running[future.key] = (future, task)
    futures.add(future)


def _result(future, task, job: Job) -> bytes:
    try:
        result = future.result()
    except Exception as error:                  # the cluster's: a worker that died too often, ...
        name = type(error).__name__
        raise ClusterError(f"the cluster could not render it ({name}: {error})",
                           job.bundles[task.scene].source, task.label or task.name) from None
    if result[0] == "error":
        kind = {"SceneError": errors.SceneError, "MeshError": errors.MeshError,
                "ImageError": errors.ImageError}.get(result[1], errors.OmbrageError)
        raise kind(*result[2:])
    return result[1]


class _Shipper:
    """The bytes of the job's files on the cluster: scattered once each when a task first
    needs them, to every worker, and released when the last task needing them is done."""

    def __init__(self, client, job: Job, todo: list) -> None:
        self.client, self.job = client, job
        self.uses = Counter(digest for task in todo for _, digest in job.bundles[task.scene].files)
        self.futures: dict = {}

    def blobs(self, bundle) -> dict:
        out = {}
        for _, digest in bundle.files:
            if digest not in self.futures:
                path = self.job.paths[digest]
                try:
                    with open(path, "rb") as fh:
                        data = fh.read()
                except OSError as e:
                    raise errors.SceneError(f"cannot read: {e.strerror or e}", path) from None
                self.futures[digest] = self.client.scatter(data, broadcast=True, hash=False)
            out[digest] = self.futures[digest]
        return out

    def finished(self, task) -> None:
        for _, digest in self.job.bundles[task.scene].files:
            self.uses[digest] -= 1
            if self.uses[digest] <= 0:
                self.futures.pop(digest, None)

    def close(self) -> None:
        self.futures.clear()


def local_threads(workers: int) -> int:
    """Threads per frame for ``workers`` local worker processes: the cores shared out."""
    return max(1, (os.cpu_count() or 1) // workers)
