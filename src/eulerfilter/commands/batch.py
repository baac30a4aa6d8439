"""Run one job per file: collect BVH, USD and glTF files, use a process pool, show progress.

A job never stops the batch: whatever one task raises (in this process or in a worker, even a
worker that dies) becomes that task's failure value, and the other tasks go on. The pool is
this module's own (not ``concurrent.futures``, whose pool breaks as a whole when one worker
dies): each worker runs one task at a time, a dead worker fails only the task it held and is
replaced, and SIGTERM or Ctrl-C in the parent stops every worker (SIGTERM unwinds them, so
their temporary files go) before the parent removes what a killed worker left.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import uuid
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from ._common import printable

#: Extensions of USD layers (the same as ``eulerfilter.usd.USD_EXTENSIONS``, which needs pxr).
USD_SUFFIXES = (".usd", ".usda", ".usdc")
#: Extensions of glTF files (``eulerfilter.gltf.GLTF_EXTENSIONS``).
GLTF_SUFFIXES = (".gltf", ".glb")
#: Extensions collected from folders, in any case.
FOLDER_SUFFIXES = (".bvh", *USD_SUFFIXES, *GLTF_SUFFIXES)
#: What :data:`FOLDER_SUFFIXES` are, for "found nothing" messages.
FOLDER_KINDS = ".bvh, " + "/".join(USD_SUFFIXES) + " or " + "/".join(GLTF_SUFFIXES) + " files"


def collect_files(
    paths: Iterable[str | os.PathLike[str]], *, skip_suffix: str | None = None,
    skip_folder: str | os.PathLike[str] | None = None,
):  # -> list of (Path, Path | None), or of (str, str | None) for URLs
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
        An fsspec URL (``memory://lib``, see :mod:`.urls`) gives ``(str, str or None)``
        pairs, for the same extensions.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> for name in ("b.bvh", "a.BVH", "a.fixed.bvh", "notes.txt", "c.usda", "d.usdz", "e.glb"):
    ...     _ = (folder / name).write_text("")
    >>> [p.name for p, _ in collect_files([folder], skip_suffix=".fixed")]
    ['a.BVH', 'b.bvh', 'c.usda', 'e.glb']
    """
    from .urls import collect_urls, is_url

    found: list[tuple[Path | str, Path | str | None]] = []
    skipped = None if skip_folder is None or is_url(skip_folder) else Path(
        skip_folder).resolve()
    for given in paths:
        if is_url(given):  # fsspec: searched as a local folder is
            found += collect_urls(str(given), FOLDER_SUFFIXES, skip_suffix=skip_suffix,
                                  skip_folder=None if skip_folder is None else str(skip_folder))
            continue
        path = Path(given)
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


def empty_folders(paths, found) -> list[str]:
    """Return the folder arguments in which :func:`collect_files` found nothing (to say so).

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> empty_folders([folder, "walk.bvh"], [(Path("walk.bvh"), None)]) == [folder]
    True
    """
    from .urls import is_folder, is_url

    def key(path) -> str:  # (a URL as given: a Path would fold its "//")
        return str(path) if is_url(path) else os.fspath(Path(path))

    roots = {key(root) for _, root in found if root is not None}
    return [str(path) for path in paths
            if (is_folder(str(path)) if is_url(path) else os.path.isdir(path))
            and key(path) not in roots]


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


class WorkerDied(Exception):
    """The worker process running a task ended without a result (killed, out of memory)."""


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


@contextlib.contextmanager
def sigterm_deferred():
    """Hold SIGTERM back while the block runs, then raise :class:`Terminated` if it came.

    For code that swallows exceptions, such as USD's module loader (a SIGTERM arriving while
    ``pxr`` loads would otherwise be lost, and the repair go on). Outside the main thread
    the block runs as it is.

    Examples
    --------
    >>> import os, signal
    >>> try:
    ...     with sigterm_deferred():
    ...         try:
    ...             os.kill(os.getpid(), signal.SIGTERM)
    ...         except BaseException:
    ...             pass  # what a loader that swallows everything does
    ... except Terminated:
    ...     print("stopped after the block")
    stopped after the block
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    arrived = []
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: arrived.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
    if arrived:
        raise Terminated(arrived[0])


def _how_it_ended(exitcode: int | None) -> str:
    """``'was killed by SIGKILL'`` / ``'exited with status 7'`` for a worker's exit code."""
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        hint = " (out of memory?)" if -exitcode == signal.SIGKILL else ""
        return f"was killed by {name}{hint}"
    return f"exited with status {exitcode}"


def _worker_main(function, connection) -> None:
    """Run ``function`` on each ``(index, task)`` received and send back the outcome."""
    signal.signal(signal.SIGTERM, raise_terminated)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C: the parent stops the workers
    try:
        while True:
            try:
                item = connection.recv()
            except (EOFError, OSError):
                return  # the parent went away
            if item is None:
                return
            index, task = item
            try:
                outcome = (index, True, function(task))
            except Exception as error:  # noqa: BLE001 - one task's failure, sent back
                outcome = (index, False, error)
            try:
                connection.send(outcome)
            except (EOFError, OSError):
                return
            except Exception as error:  # noqa: BLE001 - a result or error that cannot pickle
                connection.send((index, False, RuntimeError(f"{type(error).__name__}: {error}")))
    except Terminated:
        return  # unwound: the task's temporary files are gone
    finally:
        connection.close()


class _Worker:
    """One worker process, its end of the pipe and the task it is running (an index)."""

    def __init__(self, context: Any, function: Callable[[Any], Any]) -> None:
        self.connection, child = context.Pipe()
        self.process = context.Process(target=_worker_main, args=(function, child), daemon=True)
        self.process.start()
        child.close()
        self.task: int | None = None

    def give(self, index: int, task) -> bool:
        """Send a task (False: the worker is gone already)."""
        try:
            self.connection.send((index, task))
        except (OSError, EOFError):
            return False
        self.task = index
        return True

    def results(self):
        """Return the outcomes waiting in the pipe, without blocking."""
        found = []
        try:
            while self.connection.poll():
                found.append(self.connection.recv())
        except Exception:  # noqa: BLE001 - the pipe closed, or a message cut off by a kill
            pass
        return found


def _run_pool(function, tasks, results, *, failure, workers, progress, cleanup,
              on_result=None) -> None:
    """Run the tasks in ``workers`` processes; a worker that dies fails its task only."""
    import multiprocessing
    from multiprocessing.connection import wait

    from ..fileio import remove_private_folders

    context = multiprocessing.get_context()
    waiting = list(range(len(tasks)))
    waiting.reverse()  # popped from the end: input order
    running: list[_Worker] = []
    left = len(tasks)

    def finish(index: int, value) -> None:
        nonlocal left
        results[index] = value
        left -= 1
        _arrived(index, value, tasks, on_result, progress)

    def feed(worker: _Worker) -> None:
        worker.task = None
        if waiting:
            index = waiting.pop()
            if not worker.give(index, tasks[index]):
                waiting.append(index)  # the worker is gone: its sentinel says so next
            return
        with contextlib.suppress(OSError, EOFError):
            worker.connection.send(None)  # nothing left: the worker ends

    def reap(worker: _Worker) -> None:
        worker.process.join()
        running.remove(worker)
        worker.connection.close()
        pid = worker.process.pid
        if worker.task is not None:
            index, worker.task = worker.task, None
            error = WorkerDied(f"the worker process {_how_it_ended(worker.process.exitcode)} "
                               "before it finished this file")
            if cleanup is not None:
                with contextlib.suppress(Exception):
                    cleanup(tasks[index])
            finish(index, failure(tasks[index], error))
        remove_private_folders(pid)

    try:
        for _ in range(workers):
            worker = _Worker(context, function)
            running.append(worker)
            feed(worker)
        while left:
            by_handle = {}
            for worker in running:
                by_handle[worker.connection] = worker
                by_handle[worker.process.sentinel] = worker
            if not by_handle:  # every worker gone with tasks waiting: start one more
                worker = _Worker(context, function)
                running.append(worker)
                feed(worker)
                continue
            for handle in wait(list(by_handle)):
                worker = by_handle[handle]
                if worker not in running:
                    continue  # reaped already in this round
                outcomes = worker.results()
                for index, ok, value in outcomes:
                    if index == worker.task:
                        worker.task = None
                    finish(index, value if ok else failure(tasks[index], value))
                if handle == worker.process.sentinel or not outcomes:
                    # The process ended (or closed its pipe, which it does only to end).
                    reap(worker)
                    if waiting and len(running) < workers:
                        replacement = _Worker(context, function)
                        running.append(replacement)
                        feed(replacement)
                elif worker.task is None:
                    feed(worker)
    finally:
        _stop(running, tasks, cleanup)


def _stop(running, tasks, cleanup) -> None:
    """End every worker still running (SIGTERM unwinds them), then clean what they left."""
    from ..fileio import remove_private_folders

    for worker in running:
        with contextlib.suppress(OSError, EOFError):
            worker.connection.send(None)
        if worker.task is not None and worker.process.is_alive():
            with contextlib.suppress(OSError):
                worker.process.terminate()
    for worker in running:
        worker.process.join(timeout=10)
        if worker.process.exitcode is None:  # stuck in a system call: no unwinding then
            with contextlib.suppress(OSError):
                worker.process.kill()
            worker.process.join()
        worker.connection.close()
        if worker.task is not None and cleanup is not None:
            with contextlib.suppress(Exception):
                cleanup(tasks[worker.task])
        remove_private_folders(worker.process.pid)


def run_batch(function, tasks, *, failure, jobs: int = 1, progress: Progress | None = None,
              cleanup=None, scheduler=None, on_result=None, in_process: bool = False):
    """``[function(task) for task in tasks]``, in parallel processes when ``jobs > 1``.

    ``function`` must be importable at module level. Whatever it raises for one task (an
    ``Exception``, in this process or in a worker process) is turned into that task's result by
    ``failure(task, error)``, so one bad file never stops the others. A worker process that
    dies (SIGKILL, the out-of-memory killer, ``os._exit``) fails the one task it was running
    with a :class:`WorkerDied` error; a new worker takes over the tasks left. Results keep the
    order of ``tasks``; each is handed to ``on_result`` and counted by ``progress`` as soon as
    it arrives, in the order the tasks end.

    Parameters
    ----------
    function : callable
        Called with one task.
    tasks : iterable
        The tasks.
    failure : callable
        ``failure(task, error)`` -> the task's result when it raised.
    jobs : int, optional
        Worker processes (1: everything runs in this process).
    progress : Progress, optional
        Counts each finished task.
    cleanup : callable, optional
        ``cleanup(task)`` after the worker running ``task`` died or was stopped: removes
        what it may have left (the temporary files of its output). The private temporary
        folders of a dead worker are always removed.
    scheduler : str or distributed.Client, optional
        Run the tasks on a Dask cluster instead (:func:`run_dask`): ``"local"`` (a
        ``LocalCluster`` of ``jobs`` worker processes), a scheduler address
        (``"tcp://HOST:PORT"``) or a connected ``Client``.
    on_result : callable, optional
        ``on_result(index, result)`` for each task as it ends (a report that grows as the
        batch runs); called in this process, in the order the tasks end.
    in_process : bool, optional
        The tasks' files are seen by this process only (``memory://``): they run in this
        process, one at a time (``jobs`` is not used), or with ``scheduler`` on Dask workers
        that are threads of this process (``"local"`` starts such a cluster; another
        scheduler must have only such workers, else :class:`ProcessLocalError`).

    Examples
    --------
    >>> run_batch(abs, [-2, "x", -4], failure=lambda task, error: type(error).__name__)
    [2, 'TypeError', 4]
    >>> arrived = []
    >>> _ = run_batch(abs, [-1, -2], failure=None, on_result=lambda i, r: arrived.append((i, r)))
    >>> arrived
    [(0, 1), (1, 2)]
    """
    tasks = list(tasks)
    results: list = [None] * len(tasks)
    workers = 1 if in_process else min(jobs, len(tasks))
    if scheduler is not None:
        run_dask(function, tasks, results, failure=failure, scheduler=scheduler,
                 workers=max(jobs, 1), progress=progress, cleanup=cleanup,
                 on_result=on_result, in_process=in_process)
    elif workers <= 1:
        for index, task in enumerate(tasks):
            try:
                results[index] = function(task)
            except Exception as error:  # noqa: BLE001 - one file's failure, reported
                results[index] = failure(task, error)
            _arrived(index, results[index], tasks, on_result, progress)
    else:
        _run_pool(function, tasks, results, failure=failure, workers=workers,
                  progress=progress, cleanup=cleanup, on_result=on_result)
    if progress:
        progress.close()
    return results


def _arrived(index: int, value, tasks, on_result, progress: Progress | None) -> None:
    """Hand one task's result on as it arrives: to ``on_result``, then to the bar."""
    if on_result is not None:
        on_result(index, value)
    if progress:
        progress.update(_name(tasks[index]))


def _name(task) -> str:
    first = getattr(task, "source", task[0] if isinstance(task, tuple) else task)
    return os.path.basename(str(first))


#: How to install what ``--scheduler`` needs.
DASK_HINT = "pip install 'eulerfilter[dask]'"


class ProcessLocalError(RuntimeError):
    """Files only this process sees (``memory://``) and Dask workers in other processes."""


@contextlib.contextmanager
def dask_client(scheduler, workers: int = 1, *, in_process: bool = False):
    """Open a ``distributed.Client`` for ``scheduler`` (a context manager).

    ``"local"`` starts a ``LocalCluster`` of ``workers`` processes with one thread each and
    one task at a time (closed at the end; with ``in_process``, ``workers`` threads of this
    process instead); a string is the address of a running scheduler; a ``Client`` is used
    as it is (and left open).

    Raises
    ------
    ImportError
        ``dask.distributed`` is not installed; the message says how to install it.

    Examples
    --------
    >>> with dask_client("local", 1, in_process=True) as client:
    ...     client.submit(sum, [1, 2]).result()
    3
    """
    if not isinstance(scheduler, str):
        yield scheduler
        return
    try:
        import logging

        from distributed import Client, LocalCluster
    except ImportError as error:
        raise ImportError(f"--scheduler needs dask.distributed: {DASK_HINT}") from error
    if scheduler == "local":
        import dask

        # One file per worker at a time: a worker that dies (a file too big for memory)
        # takes only its own file down with it, not files queued behind it. No sampling
        # profiler (it interrupts the running task every 10 ms for a dashboard not shown).
        settings = {"distributed.scheduler.worker-saturation": 1.0,
                    "distributed.worker.profile.enabled": False}
        with dask.config.set(settings), LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=not in_process,
                dashboard_address=":0", silence_logs=logging.ERROR) as cluster, \
                Client(cluster) as client:
            yield client
    else:
        with Client(scheduler) as client:
            yield client


def _workers_here(client) -> bool:
    """Tell whether every worker of the client's cluster runs on this machine."""
    import socket

    local = {"127.0.0.1", "::1", "localhost", socket.gethostname()}
    with contextlib.suppress(OSError):
        local.update(socket.gethostbyname_ex(socket.gethostname())[2])
    try:
        addresses = list(client.scheduler_info()["workers"])
    except Exception:  # noqa: BLE001 - the scheduler went away: nothing is known
        return False
    for address in addresses:
        scheme, _, rest = address.partition("://")
        host = rest.rsplit(":", 1)[0].strip("[]") if scheme != "inproc" else "localhost"
        if host not in local:
            return False
    return True


def _workers_in_this_process(client) -> bool:
    """Tell whether every worker of the client's cluster is a thread of this process."""
    try:
        return set(client.run(os.getpid).values()) <= {os.getpid()}
    except Exception:  # noqa: BLE001 - the scheduler went away: nothing is known
        return False


def run_dask(function, tasks, results, *, failure, scheduler, workers: int = 1,
             progress: Progress | None = None, cleanup=None, on_result=None,
             in_process: bool = False) -> None:
    """Run the tasks on a Dask cluster: one task per file, results stream back as they end.

    The workers receive the tasks (paths and settings, never file contents) and run
    ``function`` as :func:`run_batch` does in its own workers, so they read and write with
    the same atomic writer and the outputs are the same bytes. A worker that dies is
    replaced by its nanny and the scheduler runs its task again on another worker; a task
    that kills the workers that run it too many times (``distributed.scheduler``
    ``allowed-failures``) fails with :class:`WorkerDied`. At the end ``cleanup(task)`` runs
    once per output folder, removing the temporary files of the workers that died, when
    every worker runs on this machine (:func:`_workers_here`: a process id names a writer
    only on its own machine, so on a cluster of several the files are left alone).

    Parameters
    ----------
    function, tasks, failure, progress, cleanup, on_result, in_process
        As for :func:`run_batch`; ``results`` (a list as long as ``tasks``) is filled in
        place, in the order of ``tasks``.
    scheduler : str or distributed.Client
        See :func:`dask_client`.
    workers : int, optional
        Worker processes of a ``"local"`` cluster.

    Examples
    --------
    >>> from distributed import Client
    >>> with Client(processes=False, n_workers=2, threads_per_worker=1,
    ...             dashboard_address=":0") as client:
    ...     results = [None] * 3
    ...     run_dask(abs, [-2, "x", -4], results, scheduler=client,
    ...              failure=lambda task, error: type(error).__name__)
    >>> results
    [2, 'TypeError', 4]
    """
    with dask_client(scheduler, workers, in_process=in_process) as client:
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        if in_process and not _workers_in_this_process(client):
            raise ProcessLocalError(
                "memory:// files live in this process, and this cluster's workers run in "
                "other processes, which cannot see them; use --scheduler local or --jobs")
        run = uuid.uuid4().hex[:12]  # keys unique on a cluster that other runs share
        futures = client.map(function, tasks, pure=False, key=[
            f"eulerfilter-{run}-{index}-{_name(task)}" for index, task in enumerate(tasks)])
        index_of = {future.key: index for index, future in enumerate(futures)}
        try:
            for future in as_completed(futures):
                index = index_of[future.key]
                try:
                    value = future.result()
                except KilledWorker:
                    value = failure(tasks[index], WorkerDied(
                        "the Dask workers running this file died each time it was tried"))
                except Exception as error:  # noqa: BLE001 - one task's failure, reported
                    value = failure(tasks[index], error)
                results[index] = value
                future.release()
                _arrived(index, value, tasks, on_result, progress)
        finally:
            client.cancel([future for future in futures if not future.done()])
        here = _workers_here(client)
    if cleanup is not None and here:
        seen = set()
        for task in tasks:
            folder = os.path.dirname(os.path.abspath(str(getattr(task, "target", None) or ".")))
            if folder not in seen:
                seen.add(folder)
                with contextlib.suppress(Exception):
                    cleanup(task)
