"""Many images from scenes: animation frames, a thumbnail per mesh; in this process, or on
a Dask cluster (``--scheduler``, ``--workers``).

``animation_job`` and ``scenes_job`` make a ``Job`` (tasks.py); ``run`` renders what a
folder lacks of it (writer.py: atomic files, a manifest of digests, resume), here (one
frame at a time, all cores in each) or on a cluster (cluster.py), and reports progress
through callbacks: ``start(total, kept)`` once, ``done(task)`` after each file is written.
"""

from __future__ import annotations

from dataclasses import dataclass

from .render import image_bytes
from .tasks import Bundle, ClusterError, Job, Output, Task, animation_job, bundle_of, frame_name, scenes_job
from .writer import MANIFEST, FolderWriter

__all__ = ["run", "Summary", "Job", "Task", "Bundle", "Output", "animation_job", "scenes_job", "bundle_of",
           "frame_name", "FolderWriter", "MANIFEST", "ClusterError", "dask_available", "DASK_MISSING"]

DASK_MISSING = "needs Dask: pip install \"ombrage[dask]\" (the dask and distributed packages)"


@dataclass(frozen=True)
class Summary:
    """What a run did: ``total`` tasks, ``kept`` (already written, unchanged), ``rendered``."""

    total: int
    kept: int
    rendered: int


def dask_available() -> bool:
    try:
        import dask  # noqa: F401
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def run(job: Job, folder, *, scheduler: str | None = None, workers: int | None = None, threads: int | None = None,
        protect=(), start=None, done=None) -> Summary:
    """Writes every image of ``job`` that ``folder`` lacks (or holds from another scene).

    ``scheduler`` (tcp://HOST:PORT) or ``workers`` (a local cluster of that many processes):
    on Dask; neither: in this process. ``threads``: per frame (default: all cores; with
    ``workers``, the cores shared out). ``protect``: files never overwritten (the inputs).
    Raises the first scene error (naming its frame), after which the files written stay."""
    if (scheduler or workers) and not dask_available():
        raise ClusterError(DASK_MISSING, where="--scheduler" if scheduler else "--workers")
    with FolderWriter(folder, protect) as writer:
        todo = writer.pending(job.tasks)
        if start is not None:
            start(len(job.tasks), writer.kept)
        if todo and (scheduler or workers):
            _run_cluster(job, todo, writer, scheduler, workers, threads, done)
        else:
            for task in todo:
                writer.write(task, image_bytes(job.scenes[task.scene], task, job.output, threads), done)
        return Summary(len(job.tasks), writer.kept, len(todo))


def _run_cluster(job, todo, writer, scheduler, workers, threads, done) -> None:
    from .cluster import connect, local_threads, run_on_cluster

    if threads is None and workers and not scheduler:
        threads = local_threads(workers)
    with connect(scheduler, workers) as client:
        run_on_cluster(job, todo, writer.write, client, threads, done)
