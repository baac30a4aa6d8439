"""Run one job per file: collect BVH, USD and glTF files, use a process pool, show progress.

A job never stops the batch: whatever one task raises (in this process or in a worker, even a
worker that dies) becomes that task's failure value, and the other tasks go on.
"""

from __future__ import annotations

import os
import signal
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from ._common import printable

#: Extensions of USD layers (the same as ``eulerfilter.usd.USD_EXTENSIONS``, which needs pxr).
USD_SUFFIXES = (".usd", ".usda", ".usdc")
#: Extensions of glTF files (``eulerfilter.gltf.GLTF_EXTENSIONS``).
GLTF_SUFFIXES = (".gltf", ".glb")
#: Extensions collected from folders, in any case.
FOLDER_SUFFIXES = (".bvh", *USD_SUFFIXES, *GLTF_SUFFIXES)


def collect_files(paths, *, skip_suffix: str | None = None, skip_folder=None):
    """Expand files and folders into ``(file, root)``: ``*.bvh``, ``*.usd[ac]``, ``*.gl[tf|b]``.

    Parameters
    ----------
    paths : sequence of str or os.PathLike
        Files are taken as given (any extension); folders are searched recursively, sorted,
        for ``.bvh``, ``.usd``, ``.usda``, ``.usdc``, ``.gltf`` and ``.glb`` files in any case.
    skip_suffix : str, optional
        Inside folders, skip files whose stem already ends with it (earlier outputs of
        ``fix --suffix``).
    skip_folder : str or os.PathLike, optional
        Inside folders, skip everything below this one (the output folder of an earlier run).

    Returns
    -------
    list of (Path, Path or None)
        Each file with the folder argument it was found in (None for a file argument).
        A path that does not exist is returned with root None; reading it reports the error.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> for name in ("b.bvh", "a.BVH", "a.fixed.bvh", "notes.txt", "c.usda", "d.usdz", "e.glb"):
    ...     _ = (folder / name).write_text("")
    >>> [p.name for p, _ in collect_files([folder], skip_suffix=".fixed")]
    ['a.BVH', 'b.bvh', 'c.usda', 'e.glb']
    """
    found = []
    skipped = None if skip_folder is None else Path(skip_folder).resolve()
    for path in map(Path, paths):
        if path.is_dir():
            for file in sorted(path.rglob("*")):
                if file.suffix.lower() not in FOLDER_SUFFIXES or not file.is_file():
                    continue
                if skip_suffix and file.stem.endswith(skip_suffix):
                    continue
                if skipped is not None and skipped in file.resolve().parents:
                    continue
                found.append((file, path))
        else:
            found.append((path, None))
    return found


class Progress:
    r"""A one-line progress bar (``[#####-----] 5/10 name``) redrawn with carriage returns.

    Examples
    --------
    >>> import io
    >>> stream = io.StringIO()
    >>> bar = Progress(2, stream, enabled=True)
    >>> bar.update("a.bvh"); bar.update("b.bvh"); bar.close()
    >>> stream.getvalue().split("\r")[-1].replace("\x1b[K", "").strip()
    '[####################] 2/2 b.bvh'
    """

    def __init__(self, total: int, stream=None, *, enabled: bool | None = None, width: int = 20):
        self.total = total
        self.stream = sys.stderr if stream is None else stream
        if enabled is None:
            enabled = total > 1 and getattr(self.stream, "isatty", lambda: False)()
        self.enabled = enabled
        self.width = width
        self.done = 0

    def update(self, name: str) -> None:
        """Count one finished item and redraw."""
        self.done += 1
        if not self.enabled:
            return
        filled = self.width * self.done // max(self.total, 1)
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r[{bar}] {self.done}/{self.total} {printable(name)}\x1b[K")
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line."""
        if self.enabled and self.done:
            self.stream.write("\n")
            self.stream.flush()


class Terminated(BaseException):
    """SIGTERM arrived: unwinds like Ctrl-C, so open temporary files are removed."""


def raise_terminated(signum, frame) -> None:
    """Signal handler: raise :class:`Terminated`.

    Examples
    --------
    >>> import signal
    >>> try:
    ...     raise_terminated(signal.SIGTERM, None)
    ... except Terminated as stop:
    ...     print(stop.args[0] == signal.SIGTERM)
    True
    """
    raise Terminated(signum)


def _worker_init() -> None:
    signal.signal(signal.SIGTERM, raise_terminated)


def run_batch(function, tasks, *, failure, jobs: int = 1, progress: Progress | None = None):
    """``[function(task) for task in tasks]``, in parallel processes when ``jobs > 1``.

    ``function`` must be importable at module level. Whatever it raises for one task (an
    ``Exception``, in this process or in a worker process) is turned into that task's result by
    ``failure(task, error)``, so one bad file never stops the others. Results keep the order
    of ``tasks``.

    Examples
    --------
    >>> run_batch(abs, [-2, "x", -4], failure=lambda task, error: type(error).__name__)
    [2, 'TypeError', 4]
    """
    tasks = list(tasks)
    results: list = [None] * len(tasks)
    workers = min(jobs, len(tasks))
    if workers <= 1:
        for index, task in enumerate(tasks):
            try:
                results[index] = function(task)
            except Exception as error:  # noqa: BLE001 - one file's failure, reported
                results[index] = failure(task, error)
            if progress:
                progress.update(_name(task))
    else:
        pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_init)
        try:
            futures = {pool.submit(function, task): index for index, task in enumerate(tasks)}
            for future in as_completed(futures):
                index = futures[future]
                try:
                    results[index] = future.result()
                except Exception as error:  # noqa: BLE001 - includes a worker that died
                    results[index] = failure(tasks[index], error)
                if progress:
                    progress.update(_name(tasks[index]))
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    if progress:
        progress.close()
    return results


def _name(task) -> str:
    first = getattr(task, "source", task[0] if isinstance(task, tuple) else task)
    return os.path.basename(str(first))
