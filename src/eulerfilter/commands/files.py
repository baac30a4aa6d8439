"""The per-file work of ``fix`` and ``check`` (and of the demo): read, repair, write, summarise.

Each job takes a :class:`FileTask` and returns a :class:`~.report.FileSummary`, or a
:class:`~.report.FileFailure` for any exception: a malformed file (with its line), a file that
cannot be read or written, a USD file without usd-core installed (the line says how to
install it), a glTF file whose keys cannot be repaired where they live, or an unexpected
error of eulerfilter itself, which says "internal error". Jobs are module-level functions so
that a process pool can run them.

A file is BVH, USD or glTF by its extension (:func:`file_format`); with another extension, by
its first bytes. :mod:`eulerfilter.usd` is imported only when a USD file is met, so BVH and
glTF files never need usd-core.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import posixpath
import sys
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import cast

from .. import gltf
from ..bvh import BvhError, parse_bvh, read_bvh, reorder_joints, repair, write_bvh
from ..bvh.repair import LOCK_MARGIN_DEG, REAL_JUMP_DEG
from ..fileio import OutputWarning, folders_for, open_regular, remove_stale_temporaries
from ..gltf import GltfError
from ._common import os_error_message, print_error, print_warning, write_error_message
from .batch import (
    GLTF_SUFFIXES,
    USD_SUFFIXES,
    ProcessLocalError,
    Progress,
    WorkerDied,
    run_batch,
    sigterm_deferred,
)
from .library import LibraryReport, report_format
from .limits import Limits
from .orders import Reorder
from .report import FileFailure, FileSummary, summarize, summarize_gltf, summarize_usd
from .urls import (
    Staging,
    UrlError,
    is_url,
    process_local,
    read_bytes,
    relabeled,
    write_files,
)

#: First bytes of a USD crate file and of a USD text layer.
USDC_MAGIC, USDA_MAGIC = b"PXR-USDC", b"#usda"
#: First bytes of a GLB file.
GLB_MAGIC = b"glTF"


@dataclass(frozen=True)
class FileTask:
    """One file to check or repair.

    Attributes
    ----------
    source : str
        The input as the user named it.
    target : str or None
        Where ``fix`` writes the repair (None for ``check``).
    threshold, lock_margin : float
        Degrees for real jumps and near-lock frames.
    strict : bool
        Refuse what the reader would accept with a warning (BVH).
    follow_references : bool
        USD: also the sublayers, references and payloads the file brings in (``fix``: where
        they are, so only with ``target == source``).
    limits : Limits or None
        Joint limits (``--limits``, ``--range``), resolved per file by joint name (BVH).
    strict_quaternions : bool
        USD: quaternion sign flips fail ``check`` (by default they are a note).
    reorder : Reorder or None
        ``--reorder``: other rotation orders for BVH joints and USD rotate ops (the file's
        own layer), resolved per file.
    sketches : int
        Keep the before/after curves of this many of the worst joints (USD rotate ops,
        glTF channels) of a file that needs a fix, in the summary's ``sketches`` (for
        ``--report R.html``).

    Examples
    --------
    >>> task = FileTask("walk.bvh", "walk_fixed.bvh")
    >>> task.threshold, task.lock_margin, task.limits
    (30.0, 10.0, None)
    """

    source: str
    target: str | None = None
    threshold: float = REAL_JUMP_DEG
    lock_margin: float = LOCK_MARGIN_DEG
    strict: bool = False
    follow_references: bool = False
    limits: Limits | None = None
    strict_quaternions: bool = False
    reorder: Reorder | None = None
    sketches: int = 0


def file_format(path: str | os.PathLike) -> str:
    r"""Tell how to read ``path``: ``"bvh"``, ``"usd"``, ``"usda"``, ``"usdc"`` or ``"gltf"``.

    ``.bvh`` is BVH, ``.usd``/``.usda``/``.usdc`` are USD and ``.gltf``/``.glb`` glTF, whatever
    they hold (the reader then says what is wrong; the glTF reader tells GLB from JSON by the
    content). A file with another extension is read by its content: a crate file starts with
    ``PXR-USDC`` (``"usdc"``), a text layer with ``#usda`` (``"usda"``), a GLB file with
    ``glTF`` and a glTF JSON file with ``{`` (``"gltf"``); anything else goes to the BVH
    reader, which starts with ``HIERARCHY`` and otherwise reports where the file goes wrong.

    Raises
    ------
    OSError
        A file with another extension that cannot be read.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "scene.layer"
    >>> _ = path.write_text("#usda 1.0\n")
    >>> file_format(path), file_format("walk.BVH"), file_format("shot.usdc")
    ('usda', 'bvh', 'usd')
    >>> file_format("robot.GLB")
    'gltf'
    """
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix == ".bvh":
        return "bvh"
    if suffix in USD_SUFFIXES:
        return "usd"
    if suffix in GLTF_SUFFIXES:
        return "gltf"
    with open_regular(path) as file:
        head = file.read(64)
    if head.startswith(USDC_MAGIC):
        return "usdc"
    if head.startswith(USDA_MAGIC):
        return "usda"
    text = head.removeprefix(b"\xef\xbb\xbf").lstrip()
    if head.startswith(GLB_MAGIC) or text.startswith(b"{"):
        return "gltf"
    return "bvh"


def _usd():
    """:mod:`eulerfilter.usd`; without usd-core its ImportError says how to install it.

    A SIGTERM while ``pxr`` loads is held back until the import ends, then stops the run
    (USD's loader would swallow the exception the signal raises).
    """
    with sigterm_deferred():
        from .. import usd

    return usd


def failure(task: FileTask, error: BaseException) -> FileFailure:
    """Turn any exception met while processing ``task`` into its one-line failure.

    Examples
    --------
    >>> failure(FileTask("a.bvh"), BvhError("bad", path="a.bvh", line=3))
    FileFailure(file='a.bvh', message='a.bvh:3: bad', line=3, internal=False)
    >>> failure(FileTask("a.bvh"), KeyError("x")).message
    "a.bvh: internal error: KeyError: 'x' (please report it)"
    """
    source = task.source
    if isinstance(error, NotBvhUrl):
        return FileFailure(source, str(error))
    if isinstance(error, UrlError):  # it names its URL: the input's, or the output's
        message = str(error)
        return FileFailure(source, message if message.startswith(source)
                           else f"{source}: {message}")
    if isinstance(error, (BvhError, GltfError)):
        message = str(error)
        if not message.startswith(source):
            message = f"{source}: {message}"
        return FileFailure(source, message, getattr(error, "line", None))
    if isinstance(error, WorkerDied):  # killed mid-file: not a bug of eulerfilter's
        return FileFailure(source, f"{source}: {error}")
    if isinstance(error, ImportError):  # usd-core missing: the message has the pip command
        return FileFailure(source, f"{source}: {error}")
    if isinstance(error, OSError):
        return FileFailure(source, os_error_message(error, source))
    if isinstance(error, MemoryError):
        return FileFailure(source, f"{source}: not enough memory to process this file")
    text = str(error).splitlines()[0][:300] if str(error) else ""
    detail = f"{type(error).__name__}: {text}" if text else type(error).__name__
    return FileFailure(source, f"{source}: internal error: {detail} (please report it)",
                       internal=True)


def read_and_repair(task: FileTask):
    """Read a BVH file and compute its repair, as ``check``, ``fix`` and ``plot`` all do.

    The limits and the orders of ``--reorder`` are resolved for the file's joints (``auto``
    from the advice of a repair without reordering; limits name channels by axis, so they
    hold in the new orders too). Returns ``(motion, result, notes)``, ``notes`` the
    warnings about the file's options: limits entries and ``--reorder`` patterns that match
    no joint, as ``(kind, pattern)`` pairs.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from eulerfilter.bvh import JointSpec, format_bvh
    >>> spec = [JointSpec("Hips", None, (0, 0, 0), ("Zrotation", "Yrotation", "Xrotation"))]
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "spin.bvh"
    >>> _ = path.write_text(format_bvh(spec, [[170, 0, 0], [-175, 0, 0]], 0.04))
    >>> motion, result, notes = read_and_repair(FileTask(str(path)))
    >>> result.joints[0].wrap_frames, notes
    ((1,), ())
    """
    if is_url(task.source):
        if posixpath.splitext(task.source)[1].lower() != ".bvh":
            raise NotBvhUrl(f"{task.source}: plot reads only BVH files from fsspec URLs")
        motion = parse_bvh(read_bytes(task.source), source=task.source, strict=task.strict)
    else:
        motion = read_bvh(task.source, strict=task.strict)
    notes = []
    limits = None
    if task.limits is not None:
        notes += [("limits", pattern) for pattern in task.limits.unmatched(motion.joints)]
        limits = task.limits.for_joints(motion.joints)
    orders = None
    if task.reorder is not None:
        notes += [("reorder", pattern) for pattern in task.reorder.unmatched(motion.joints)]
        reports = None
        if task.reorder.auto:
            reports = repair(motion, threshold=task.threshold, lock_margin=task.lock_margin,
                             limits=limits).joints
        orders = task.reorder.orders_for(motion.joints, reports)
        if orders and task.limits is not None:
            preview, _ = reorder_joints(motion, orders)  # limits in the new channel orders
            limits = task.limits.for_joints(preview.joints)
    result = repair(motion, threshold=task.threshold, lock_margin=task.lock_margin,
                    limits=limits, orders=orders)
    return motion, result, tuple(notes)


def check_file(task: FileTask) -> FileSummary | FileFailure:
    """Read and analyse one file; every error comes back as a failure, never raised.

    Examples
    --------
    >>> check_file(FileTask("missing.bvh")).message
    'missing.bvh: No such file or directory'
    """
    if is_url(task.source):
        return _on_urls(task, check_file)
    try:
        kind = file_format(task.source)
        if kind == "gltf":
            summary = summarize_gltf(gltf.check_file(task.source, threshold=task.threshold),
                                     task.source, sketches=task.sketches)
            return _with_warnings(summary, _gltf_option_warnings(task))
        if kind != "bvh":
            return _check_usd(task, kind)
        return _bvh_summary(task)[1]
    except Exception as error:  # noqa: BLE001 - reported as this file's failure
        return failure(task, error)


def _usd_failure(task: FileTask, error: BaseException) -> FileFailure:
    """Turn a UsdRepairError (it names the layer, attribute, time code) into the file's line."""
    message = str(error)
    if not message.startswith(task.source):
        message = f"{task.source}: {message}"
    return FileFailure(task.source, message)


def usd_encoding(kind: str) -> str | None:
    """Return the ``encoding=`` of the USD readers for a :func:`file_format` answer.

    Examples
    --------
    >>> usd_encoding("usd"), usd_encoding("usda")
    (None, 'usda')
    """
    return kind if kind in ("usda", "usdc") else None


def _check_usd(task: FileTask, kind: str) -> FileSummary | FileFailure:
    usd = _usd()
    try:
        orders, notes = _usd_orders(task, kind)
        report = usd.check_file(task.source, follow_references=task.follow_references,
                                threshold=task.threshold, lock_margin=task.lock_margin,
                                encoding=usd_encoding(kind), orders=orders)
    except usd.UsdRepairError as error:
        return _usd_failure(task, error)
    summary = summarize_usd(report, task.source, strict_quaternions=task.strict_quaternions,
                            notes=notes, sketches=task.sketches)
    return _with_warnings(summary, _usd_option_warnings(task))


def _usd_orders(task: FileTask, kind: str) -> tuple[dict[str, str] | None, tuple]:
    """``--reorder`` for a USD file: attribute path -> order, and the unmatched patterns.

    ``auto`` and the patterns are resolved on a check of the file's own layer (the advice
    of a repair without reordering), as for BVH joints.
    """
    if task.reorder is None or task.follow_references:
        return None, ()
    report = _usd().check_file(task.source, threshold=task.threshold,
                               lock_margin=task.lock_margin, encoding=usd_encoding(kind))
    orders, unmatched = task.reorder.for_ops(report.ops)
    return orders, tuple(("reorder", pattern) for pattern in unmatched)


def _gltf_option_warnings(task: FileTask) -> tuple[str, ...]:
    """``--limits`` and ``--reorder`` name BVH joints: glTF rotations are quaternions."""
    found = _limits_warning(task, "glTF")
    if task.reorder is None:
        return found
    return found + (f"{task.source}: --reorder applies to BVH joints; glTF rotations are "
                    "quaternions and have no rotation order",)


def _limits_warning(task: FileTask, kind: str) -> tuple[str, ...]:
    """Joint limits are BVH's (channels by joint name): say so, not silently ignore them.

    Examples
    --------
    >>> from eulerfilter.commands.limits import Limits
    >>> task = FileTask("scene.usda", limits=Limits((), (-180.0, 180.0)))
    >>> _limits_warning(task, "USD")[0]
    'scene.usda: --limits and --range apply to BVH joints; not applied to this USD file'
    """
    if task.limits is None:
        return ()
    return (f"{task.source}: --limits and --range apply to BVH joints; not applied to this "
            f"{kind} file",)


def _usd_option_warnings(task: FileTask) -> tuple[str, ...]:
    """``--limits`` (BVH only), and ``--reorder`` with ``--follow-references`` (not done)."""
    found = _limits_warning(task, "USD")
    if task.reorder is None or not task.follow_references:
        return found
    return found + (f"{task.source}: --reorder is not applied with --follow-references; the rotate "
            "ops keep their order (check gives the advice)",)


def _fix_usd(task: FileTask, kind: str) -> FileSummary | FileFailure:
    output = cast(str, task.target)  # a task that fixes has an output
    usd = _usd()
    try:
        orders, notes = _usd_orders(task, kind)
        with _output_warnings() as kept, folders_for(output):
            report = usd.repair_file(task.source, output,
                                     follow_references=task.follow_references,
                                     threshold=task.threshold, lock_margin=task.lock_margin,
                                     encoding=usd_encoding(kind), orders=orders)
    except usd.UsdRepairError as error:
        return _usd_failure(task, error)
    except OSError as error:
        readable = os.path.isfile(task.source) and os.access(task.source, os.R_OK)
        if readable and error.filename is not None and _on_the_way(error.filename, output):
            return FileFailure(task.source, write_error_message(output, error))
        raise
    summary = summarize_usd(report, task.source, output, notes=notes, sketches=task.sketches)
    return _with_warnings(summary, tuple(kept) + _usd_option_warnings(task))


@contextlib.contextmanager
def _output_warnings() -> Iterator[list[str]]:
    """Collect the writer's :class:`~eulerfilter.fileio.OutputWarning` lines (owner, links)."""
    kept: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", OutputWarning)
        try:
            yield kept
        finally:
            kept += [str(w.message) for w in caught if issubclass(w.category, OutputWarning)]


def _with_warnings(summary, extra):
    if not extra:
        return summary
    return dataclasses.replace(summary, warnings=tuple(summary.warnings) + tuple(extra))


def _fix_gltf(task: FileTask) -> FileSummary | FileFailure:
    output = cast(str, task.target)  # a task that fixes has an output
    # Through a symbolic link, as for BVH: the file it points to is replaced, the link stays.
    target = os.path.realpath(output) if os.path.islink(output) else output

    def repair_file():
        return gltf.repair_file(task.source, target, threshold=task.threshold)

    try:
        try:
            report = repair_file()
        except FileNotFoundError as error:
            # The output folder is missing: made only once the file proved repairable.
            # (The buffer files go first, beside the output: their name counts too.)
            folder = os.path.dirname(os.path.abspath(target))
            if error.filename is None or os.path.isdir(folder) or not _on_the_way(
                    os.path.dirname(os.path.abspath(os.fsdecode(error.filename))), target):
                raise
            os.makedirs(folder, exist_ok=True)
            report = repair_file()
    except OSError as error:
        readable = os.path.isfile(task.source) and os.access(task.source, os.R_OK)
        name = None if error.filename is None else os.fsdecode(error.filename)
        beside = name is not None and not isinstance(error, FileNotFoundError) and _on_the_way(
            os.path.dirname(os.path.abspath(name)), target)  # a buffer file of the output
        if readable and name is not None and (_on_the_way(name, target) or beside):
            return FileFailure(task.source, write_error_message(output, error))
        raise
    return _with_warnings(summarize_gltf(report, task.source, output, sketches=task.sketches),
                          _gltf_option_warnings(task))


def _on_the_way(name, target: str) -> bool:
    """Tell whether ``name`` is ``target`` or one of the folders it is written in."""
    target = os.path.abspath(target)
    name = os.path.abspath(os.fsdecode(name))
    return same_file(name, target) or target.startswith(name.rstrip(os.sep) + os.sep)


def same_file(first: str | os.PathLike, second: str | os.PathLike) -> bool:
    """Tell whether two names are one file: ``samefile`` when both exist, else ``realpath``.

    Examples
    --------
    >>> same_file("a/../b.bvh", "b.bvh")
    True
    """
    try:
        return os.path.samefile(first, second)
    except OSError:
        return os.path.realpath(first) == os.path.realpath(second)


def fix_file(task: FileTask) -> FileSummary | FileFailure:
    r"""Read, repair and write one file; every error comes back as a failure, never raised.

    An in-place repair that changes nothing leaves the file untouched; one through a symbolic
    link repairs the file it points to (the link stays). Any other output replaces a link at
    the destination, never what it points to. Folders made for the output are removed again
    when the write fails. What the writer could not keep (the owner, other hard links) comes
    back in the summary's warnings.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "a.bvh").write_text("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\n"
    ...     "CHANNELS 3 Zrotation Xrotation Yrotation\n}\nMOTION\nFrames: 2\n"
    ...     "Frame Time: 0.1\n170 0 0\n-170 0 0\n")
    >>> summary = fix_file(FileTask(str(folder / "a.bvh"), str(folder / "b.bvh")))
    >>> summary.wraps, (folder / "b.bvh").read_text().splitlines()[-1]
    (1, '190 0 0')
    """
    output = cast(str, task.target)  # a task that fixes has an output
    if is_url(task.source) or is_url(output):
        return _on_urls(task, fix_file)
    try:
        kind = file_format(task.source)
        if kind == "gltf":
            return _fix_gltf(task)
        if kind != "bvh":
            return _fix_usd(task, kind)
        result, summary = _bvh_summary(task, output)
    except Exception as error:  # noqa: BLE001 - reported as this file's failure
        return failure(task, error)
    in_place = same_file(task.source, output)
    if result.needs_fix or not in_place:
        try:
            with _output_warnings() as kept, folders_for(output):
                write_bvh(result, output, follow_links=in_place)
        except OSError as error:
            return FileFailure(task.source, write_error_message(output, error))
        except Exception as error:  # noqa: BLE001
            return failure(task, error)
        summary = _with_warnings(summary, kept)
    return summary


def _bvh_summary(task: FileTask, output: str | None = None):
    """Read and repair a BVH task: ``(result, summary)``, the summary with its pictures."""
    motion, result, notes = read_and_repair(task)
    summary = summarize(result, task.source, output, warnings=getattr(motion, "warnings", ()),
                        notes=notes, sketches=task.sketches)
    return result, summary


class NotBvhUrl(ValueError):
    """A URL input that ``plot`` cannot read (it reads BVH files only through fsspec)."""


def _on_urls(task: FileTask, job) -> FileSummary | FileFailure:
    """Run ``job`` (:func:`check_file` or :func:`fix_file`) where a task names fsspec URLs.

    The URL input is copied into a private local folder (:class:`~.urls.Staging`), the job
    runs on the copies as on local files, what it wrote for a URL output is uploaded (all
    to temporary names first, then moved), and the summary names the URLs. The folder is
    removed in every case.
    """
    try:
        with Staging() as staging:
            source = staging.fetch(task.source) if is_url(task.source) else task.source
            target = task.target
            if target is not None and is_url(target):
                try:
                    target = staging.local(target)
                except ImportError as error:  # no backend for the output's scheme
                    return FileFailure(task.source, f"{target}: cannot write: {error}")
            if task.follow_references and file_format(source) not in ("bvh", "gltf"):
                return FileFailure(task.source, f"{task.source}: --follow-references is not "
                                   "available for fsspec URLs (the layers a USD file brings "
                                   "in are not copied); repair the layer alone, without it, "
                                   "or a local copy of the whole set")
            summary = job(dataclasses.replace(task, source=source, target=target))
            if not summary.failed and target != task.target:
                try:
                    staging.upload()
                except OSError as error:
                    return FileFailure(task.source,
                                       write_error_message(cast(str, task.target), error))
            return dataclasses.replace(relabeled(summary, staging.relabel), file=task.source)
    except Exception as error:  # noqa: BLE001 - reported as this file's failure
        return failure(task, error)


def _remove_leftovers(task: FileTask) -> None:
    """After the worker repairing ``task`` died: remove its temporary output files, if any."""
    if task.target is not None and not is_url(task.target):
        remove_stale_temporaries(os.path.dirname(os.path.abspath(task.target)))


def run_files(command: str, job, tasks: list[FileTask], args) -> list:
    r"""Run ``job`` over ``tasks`` as ``fix`` and ``check`` do; report problems; print JSON.

    Progress goes to stderr (a bar on a terminal unless ``--no-progress``), then each failed
    file's one line and each warning, in input order; with ``--json`` the summaries are
    printed. With ``--scheduler`` the tasks run on a Dask cluster (:func:`.batch.run_dask`).
    Tasks on ``memory://`` URLs, which only this process sees, run in this process
    (``--jobs`` one at a time; ``--scheduler local`` on worker threads).
    Returns the summaries (FileSummary or FileFailure, input order).

    Raises
    ------
    BatchError
        ``--scheduler`` without dask installed, or a scheduler that cannot be reached.

    Examples
    --------
    >>> import argparse, contextlib, io
    >>> args = argparse.Namespace(no_progress=True, jobs=1, json=False)
    >>> with contextlib.redirect_stderr(io.StringIO()) as err:
    ...     [summary] = run_files("check", check_file, [FileTask("gone.bvh")], args)
    >>> summary.failed, err.getvalue()
    (True, 'eulerfilter check: error: gone.bvh: No such file or directory\n')
    """
    progress = Progress(len(tasks), sys.stderr, enabled=False if args.no_progress else None)
    scheduler = getattr(args, "scheduler", None)
    relative = [name for t in tasks for name in (t.source, t.target)
                if name is not None and not is_url(name) and not os.path.isabs(name)]
    if scheduler not in (None, "local") and relative:
        print_warning(command, f"--scheduler {scheduler}: {relative[0]}"
                      f"{f' and {len(relative) - 1} more' if len(relative) > 1 else ''}: "
                      "a relative path is found by each worker from its own folder; give "
                      "absolute paths that every worker sees")
    here = any(process_local(name) for t in tasks for name in (t.source, t.target)
               if name is not None)
    # The report takes each file as it ends (it keeps only that file's facts and picture).
    gathered = LibraryReport(command) if getattr(args, "report", None) else None
    on_result = None if gathered is None else (
        lambda index, result: gathered.add(result, index=index))
    try:
        summaries = run_batch(job, tasks, failure=failure, jobs=args.jobs, progress=progress,
                              cleanup=_remove_leftovers, scheduler=scheduler,
                              on_result=on_result, in_process=here)
    except (ImportError, OSError, ProcessLocalError) as error:
        if scheduler is None:
            raise
        raise BatchError(f"--scheduler {scheduler}: {error}") from error
    return _finish(command, args, summaries, gathered)


def _finish(command: str, args, summaries: list, gathered: LibraryReport | None = None) -> list:
    """Print each failure and warning, the JSON with ``--json``, and write ``--report``."""
    for summary in summaries:
        if summary.failed:
            print_error(command, summary.message)
        else:
            for warning in summary.warnings:
                print_warning(command, warning)
    if args.json:
        print(json.dumps([s.to_json() for s in summaries], indent=2))
    report = getattr(args, "report", None)
    if report:
        try:
            assert gathered is not None  # run_files gathers whenever --report is given
            if is_url(report):
                _write_report_url(gathered, report)
            else:
                gathered.write(report)
        except OSError as error:
            raise BatchError(f"--report: {write_error_message(report, error)}") from error
    return summaries


def _write_report_url(gathered: LibraryReport, report: str) -> None:
    """Write ``--report URL``: locally first, then uploaded as an output is (all or nothing).

    The local file has the URL's name, so the report's format is the one its extension says.
    """
    from ..fileio import private_folder

    folder = private_folder()
    try:
        local = os.path.join(folder.name, posixpath.basename(report.rstrip("/")) or "report")
        gathered.write(local)
        write_files([(report, Path(local))])
    finally:
        folder.cleanup()


class BatchError(Exception):
    """The batch could not run or be reported as asked (a scheduler, the report's file)."""


def report_sketches(args) -> int:
    """How many joints per flagged file a ``--report`` draws: 3 for a page, else 0.

    Examples
    --------
    >>> import argparse
    >>> report_sketches(argparse.Namespace(report="r.html")), report_sketches(argparse.Namespace())
    (3, 0)
    """
    report = getattr(args, "report", None)
    return 3 if report and report_format(report) == "html" else 0
