"""``eulerfilter fix``: repair BVH, USD and glTF files (wraps, flips, quaternion signs), atomically.

Where the output goes must be named: ``-o OUT`` (one input file), ``--out-dir DIR`` (folder
arguments keep their sub-folders), ``--suffix S`` (``walk.bvh`` -> ``walk{S}.bvh`` beside the
input; ``scene.usdc`` -> ``scene{S}.usdc``) or ``--in-place``. A glTF file keeps its
container (``.gltf`` JSON or ``.glb`` binary); a ``.gltf`` file's buffer files are written
beside the output (renamed ``<output>.bin`` where they would replace an input); two
documents whose buffer files would land on one name (both ``data.bin`` in one ``--out-dir``)
are a usage error, never one document reading the other's data. USD files
keep their extension and encoding; ``--follow-references`` repairs the layers a USD file
brings in where they are, so it needs ``--in-place``. Without one of them the command refuses
with a usage error (exit 2): an input is never overwritten unless ``--in-place`` says so.
Every output is written to a temporary file in its folder and renamed over the destination: a
symbolic link there is replaced (nothing is written where it points), except with
``--in-place``, which repairs the file the link points to (the link stays). A bad file is
reported on stderr with its name and line and the others still go on (exit 1).
"""

from __future__ import annotations

import argparse
import os
import posixpath
import shlex
from pathlib import Path, PurePath, PurePosixPath
from typing import TYPE_CHECKING

from . import SUMMARIES
from ._common import ExitCode, add_bvh_options, fail, plain, print_warning, usage_error
from .batch import FOLDER_KINDS, GLTF_SUFFIXES, USD_SUFFIXES, collect_files
from .limits import LimitsFileError, limits_from_args
from .orders import reorder_from_args
from .urls import (
    UrlError,
    below,
    document_head,
    exists,
    file_system,
    indexed_buffer_uris,
    is_folder,
    is_url,
    local_paths,
    report_problem,
    url_key,
)
from .urls import relative as url_relative

if TYPE_CHECKING:
    from ._common import Subparsers
    from .files import FileFailure, FileSummary, FileTask

COMMAND = "fix"
DESCRIPTION = plain(__doc__.split("\n\n", 1)[1])


def add_parser(subparsers: Subparsers) -> None:
    """Register ``fix`` and its options."""
    parser = subparsers.add_parser(
        COMMAND,
        help=SUMMARIES[COMMAND],
        description="Repair BVH, USD and glTF files or folders of them (recursive *.bvh, "
        "*.usd, *.usda, *.usdc, *.gltf, *.glb). " + DESCRIPTION,
    )
    parser.add_argument("inputs", nargs="+", metavar="IN", help="BVH, USD or glTF files or folders")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("-o", "--output", metavar="OUT", help="output file (one input file only)")
    where.add_argument("--out-dir", metavar="DIR", help="folder for the outputs (created)")
    where.add_argument("--suffix", metavar="S", help="write IN as <stem>S<extension> beside it")
    where.add_argument("--in-place", action="store_true", help="overwrite the inputs")
    add_bvh_options(parser, "process")
    parser.set_defaults(run=run, parser=parser)


def fix_file(task: FileTask) -> FileSummary | FileFailure:
    """Repair one file: :func:`eulerfilter.commands.files.fix_file`, loaded on first use.

    :func:`run` calls the work through this name, so that it can be replaced here.

    Examples
    --------
    >>> from eulerfilter.commands.files import FileTask
    >>> fix_file(FileTask("missing.bvh", "out.bvh")).message
    'missing.bvh: No such file or directory'
    """
    from . import files

    return files.fix_file(task)


def _key(path: Path | str) -> str | tuple[str, str]:
    """One key per file: a URL's store and normalised path, a local file's real path."""
    if is_url(path):
        try:
            return url_key(str(path))
        except (ImportError, UrlError):  # (the task's line says what is wrong)
            return str(path)
    return os.path.normcase(os.path.realpath(path))


def _url_folder_problem(args: argparse.Namespace) -> str | None:
    """:func:`_check_destination` for ``-o URL`` and ``--out-dir URL``, as for local ones."""
    for option, value in (("-o/--output", args.output), ("--out-dir", args.out_dir)):
        if value and is_url(value):
            try:
                file_system(value)
            except UrlError as error:  # a misspelt scheme: refused before any work is done
                return f"{option}: {error}"
            except ImportError:  # (each file's line says what to install)
                pass
    if args.output and is_url(args.output) and (args.output.endswith("/")
                                                 or is_folder(args.output)):
        return _output_is_a_folder(args)
    if not (args.out_dir and is_url(args.out_dir)):
        return None
    if exists(args.out_dir) and not is_folder(args.out_dir):
        return f"--out-dir: {args.out_dir} is a file, expected a folder"
    out = _key(args.out_dir)
    for name in args.inputs:
        if is_url(name) and is_folder(name) and (_key(name) == out or below(name, args.out_dir)):
            return (f"--out-dir {args.out_dir} holds the input folder {name}, whose files "
                    "would be skipped as earlier outputs; "
                    + _alternatives(args, f"--out-dir {shlex.quote(args.out_dir)}",
                                    "name another folder"))
    return None


def _check_destination(args: argparse.Namespace) -> str | None:
    """Return a usage-error message for a destination the user cannot mean, else None."""
    if not (args.output or args.out_dir or args.suffix is not None or args.in_place):
        return (
            "name where to write: -o OUT, --out-dir DIR, --suffix S or --in-place "
            "(the input is never overwritten without --in-place)"
        )
    if args.follow_references and not args.in_place:
        return ("--follow-references repairs the files a USD file brings in where they are: "
                "it needs --in-place")
    if args.suffix is not None and (not args.suffix or os.sep in args.suffix or "/" in args.suffix):
        return f"--suffix: expected a non-empty name part without '/', got {args.suffix!r}"
    if "-" in args.inputs and not os.path.exists("-"):
        return "'-' (standard input) is not supported: name the files to repair"
    if args.output == "-":
        return ("-o/--output: '-' (standard output) is not supported: a repair is written to "
                "a file; name one")
    if args.output and is_url(args.output) or args.out_dir and is_url(args.out_dir):
        return _url_folder_problem(args)
    if args.output and (args.output.endswith(("/", os.sep)) or os.path.isdir(args.output)):
        return _output_is_a_folder(args)
    if args.out_dir:
        if os.path.exists(args.out_dir) and not os.path.isdir(args.out_dir):
            return f"--out-dir: {args.out_dir} is a file, expected a folder"
        out_dir = Path(args.out_dir).resolve()
        for name in args.inputs:
            folder = Path(name)
            if folder.is_dir() and (folder.resolve() == out_dir
                                    or out_dir in folder.resolve().parents):
                return (f"--out-dir {args.out_dir} holds the input folder {name}, whose files "
                        "would be skipped as earlier outputs; "
                        + _alternatives(args, f"--out-dir {shlex.quote(args.out_dir)}",
                                        "name another folder"))
    return None


#: The name part ``fix`` suggests for an output written beside its input.
SUGGESTED_SUFFIX = "_fixed"


def _accepted(args: argparse.Namespace, **change: object) -> bool:
    """Tell whether the command line with ``change`` made would plan its outputs."""
    trial = {**vars(args), "output": None, "out_dir": None, "suffix": None, "in_place": False}
    return not isinstance(plan_outputs(argparse.Namespace(**{**trial, **change})), str)


def _alternatives(args: argparse.Namespace, instead: str, *first: str) -> str:
    """Say what to write instead of ``instead`` (an option that would write over the input).

    After the ways in ``first``, each suggestion is one the command accepts: a new file name
    beside the input (one input file), ``--suffix``, and ``--in-place``.
    """
    ways = list(first)
    if len(args.inputs) == 1 and is_url(args.inputs[0]) and not is_folder(args.inputs[0]):
        stem, extension = posixpath.splitext(args.inputs[0])
        named = f"{stem}{SUGGESTED_SUFFIX}{extension}"
        if _accepted(args, output=named):
            ways.append(f"name a new file (-o {shlex.quote(named)})")
    elif len(args.inputs) == 1 and os.path.isfile(args.inputs[0]):
        source = Path(args.inputs[0])
        folder = args.output if args.output and os.path.isdir(args.output) else source.parent
        named = str(Path(folder) / f"{source.stem}{SUGGESTED_SUFFIX}{source.suffix}")
        if _accepted(args, output=named):
            ways.append(f"name a new file (-o {shlex.quote(named)})")
    if _accepted(args, suffix=SUGGESTED_SUFFIX):
        ways.append(f"write beside the input (--suffix {SUGGESTED_SUFFIX})")
    ways.append("overwrite the input (--in-place)")
    listed = ", ".join(ways[:-1]) + " or " + ways[-1] if len(ways) > 1 else ways[0]
    return f"instead of {instead}, {listed}"


def _output_is_a_folder(args: argparse.Namespace) -> str:
    """Word the refusal of ``-o`` naming a folder: ``--out-dir`` if accepted, else what is."""
    folder = args.output
    if _accepted(args, out_dir=folder):
        return (f"-o/--output: {folder} is a folder; use --out-dir {shlex.quote(folder)} to "
                "write into it")
    return (f"-o/--output: {folder} is a folder that holds the input (--out-dir refuses it "
            f"too); {_alternatives(args, '-o ' + shlex.quote(folder))}")


def _output_kind(source: PurePath, target: PurePath) -> str | None:
    """Return a usage-error message if ``-o`` names another format than the input's.

    BVH, USD and glTF differ; so do ``.gltf`` (JSON) and ``.glb`` (binary), since the output
    keeps its container.
    """
    kinds = {".bvh": "BVH", **dict.fromkeys(USD_SUFFIXES, "USD"), ".gltf": "glTF JSON",
             ".glb": "GLB"}
    given, wanted = kinds.get(source.suffix.lower()), kinds.get(target.suffix.lower())
    if given and wanted and given != wanted:
        names = {"BVH": ".bvh", "USD": ".usd, .usda or .usdc", "glTF JSON": ".gltf",
                 "GLB": ".glb"}[given]
        return (f"-o/--output: {source} is a {given} file; the output keeps its format, so "
                f"name it {names}, got {target}")
    return None


def plan_outputs(args: argparse.Namespace) -> list[tuple[str, str]] | str:
    """``(input, output)`` pairs, or a usage-error message."""
    from .files import same_file  # (the formats load when the command runs, not for --help)

    problem = _check_destination(args)
    if problem:
        return problem
    urls = [is_url(name) for name in (*args.inputs, args.out_dir or "", args.output or "")]
    files = collect_files(args.inputs, skip_suffix=args.suffix, skip_folder=args.out_dir)
    if not files:
        return f"no {FOLDER_KINDS} found in " + ", ".join(args.inputs)
    if any(urls):
        return _plan_url_outputs(args, files)
    if args.output:
        if len(files) != 1 or files[0][1] is not None:
            return "-o/--output takes exactly one input file; use --out-dir for several"
        problem = _output_kind(files[0][0], Path(args.output))
        if problem:
            return problem
        pairs = [(files[0][0], Path(args.output))]
    elif args.out_dir:
        out_dir = Path(args.out_dir)
        pairs = [
            (file, out_dir / (file.relative_to(root) if root is not None else file.name))
            for file, root in files
        ]
        inside = os.path.realpath(out_dir)
        for _, target in pairs:
            folder = os.path.realpath(target.parent)
            if os.path.commonpath([inside, folder]) != inside:
                return (f"--out-dir: {target} would be written outside {out_dir}, through a "
                        "symbolic link to a folder; nothing is written outside the folder "
                        "given")
    elif args.suffix:
        pairs = [(file, file.with_name(file.stem + args.suffix + file.suffix)) for file, _ in files]
    else:
        pairs = [(file, file) for file, _ in files]
    seen: dict[str | tuple[str, str], Path] = {}
    for source, target in pairs:
        key = _key(target)
        if key in seen:
            return f"{seen[key]} and {source} would both be written to {target}"
        seen[key] = source
        if not args.in_place and same_file(source, target):
            given = (f"-o {shlex.quote(args.output)}" if args.output else
                     f"--out-dir {shlex.quote(args.out_dir)}" if args.out_dir else
                     f"--suffix {shlex.quote(args.suffix)}")
            return f"{source}: the output is the input; {_alternatives(args, given)}"
    planned = [(str(source), str(target)) for source, target in pairs]
    return (None if args.in_place else _buffer_clash(planned)) or planned


def _plan_url_outputs(args: argparse.Namespace, files: list[tuple[Path | str, Path | str | None]],
                      ) -> list[tuple[str, str]] | str:
    """:func:`plan_outputs` where an input or the destination is an fsspec URL."""
    if args.output:
        if len(files) != 1 or files[0][1] is not None:
            return "-o/--output takes exactly one input file; use --out-dir for several"
        # (Only the extensions count: a PurePosixPath reads them from a URL as from a path.)
        problem = _output_kind(PurePosixPath(str(files[0][0])), PurePosixPath(args.output))
        if problem:
            return problem
        pairs = [(str(files[0][0]), args.output)]
    elif args.out_dir:
        out = args.out_dir.rstrip("/")
        pairs = []
        for file, root in files:
            if root is None:
                name = posixpath.basename(str(file))
            elif is_url(file):
                name = url_relative(str(file), str(root))
            else:
                name = Path(file).relative_to(root).as_posix()
            pairs.append((str(file), f"{out}/{name}" if is_url(out) else str(Path(out, name))))
    elif args.suffix:
        pairs = []
        for file, _ in files:
            stem, extension = posixpath.splitext(str(file))
            pairs.append((str(file), stem + args.suffix + extension))
    else:
        pairs = [(str(file), str(file)) for file, _ in files]
    seen: dict[object, str] = {}
    for source, target in pairs:
        key = _key(target)
        if key in seen:
            return f"{seen[key]} and {source} would both be written to {target}"
        seen[key] = source
        if not args.in_place and _key(source) == key:
            given = (f"-o {shlex.quote(args.output)}" if args.output else
                     f"--out-dir {shlex.quote(args.out_dir)}" if args.out_dir else
                     f"--suffix {shlex.quote(args.suffix)}")
            return f"{source}: the output is the input; {_alternatives(args, given)}"
    return (None if args.in_place else _buffer_clash(pairs)) or pairs


def _buffer_places(source: str, target: str) -> list[tuple[str, str | tuple[str, str], str]]:
    """Return the buffer files the repair of a glTF ``source`` writes beside ``target``.

    ``(uri, key, name)`` per external buffer, placed as :func:`eulerfilter.gltf.repair_file`
    places them: under its URI from the output's folder, or ``<output stem>[_i].bin`` where
    that would replace an input buffer, the output, or leave the output's folder. Nothing
    for a file that is no glTF document or cannot be read (its task says so).
    """
    if posixpath.splitext(target)[1].lower() not in GLTF_SUFFIXES:
        return []
    try:
        uris = indexed_buffer_uris(document_head(source))
        inputs = {_key(_beside(source, uri)[0]) for _, uri in uris}
    except (OSError, ImportError, ValueError):
        return []
    stem = posixpath.splitext(posixpath.basename(target))[0]
    places = []
    for index, uri in uris:
        name, inside = _beside(target, uri)
        if not inside or _key(name) in inputs or _key(name) == _key(target):
            name = _beside(target, f"{stem}{'' if len(uris) == 1 else f'_{index}'}.bin")[0]
        places.append((uri, _key(name), name))
    return places


def _beside(document: str, uri: str) -> tuple[str, bool]:
    """Return the file a relative ``uri`` names from ``document``, and if it is in its folder."""
    if is_url(document):
        fs, path = file_system(document)
        folder = posixpath.dirname(posixpath.normpath(posixpath.join("/", path)))
        place = posixpath.normpath(posixpath.join(folder, uri))
        return fs.unstrip_protocol(place), place.startswith(folder.rstrip("/") + "/")
    folder = os.path.dirname(os.path.abspath(document))
    place = os.path.normpath(os.path.join(folder, uri))
    return place, place.startswith(folder.rstrip(os.sep) + os.sep)


def _buffer_clash(pairs: list[tuple[str, str]]) -> str | None:
    """Return the usage error where two outputs would write one buffer file, else None.

    Two glTF documents that both name ``data.bin``, written to one folder, would leave one
    ``data.bin``: one document would play the other's animation. Refused before anything
    is written, locally and on URLs alike.
    """
    outputs = {_key(target): source for source, target in pairs}
    written: dict[str | tuple[str, str], tuple[str, str]] = {}
    for source, target in pairs:
        for uri, key, name in _buffer_places(source, target):
            if key in written and written[key][0] != source:
                other, other_uri = written[key]
                return (f"{other} and {source} would both write the buffer file {name} "
                        f"(buffer uris {other_uri!r} and {uri!r}), and one document would "
                        "read the other's data; write them to different folders")
            if key in outputs and outputs[key] != source:
                return (f"the buffer file {name} of {source} (buffer uri {uri!r}) would "
                        f"replace the output of {outputs[key]}; write them to different "
                        "folders")
            written[key] = (source, uri)
    return None


def _found_nothing(folder: str, sources: list[str]) -> bool:
    """Tell whether ``folder`` (local or a URL) is a folder that gave no input file."""
    if is_url(folder):
        return is_folder(folder) and not any(is_url(s) and below(s, folder) for s in sources)
    return os.path.isdir(folder) and not any(
        not is_url(s) and Path(s).is_relative_to(folder) for s in sources)


def run(args: argparse.Namespace) -> int:
    """Repair the files; 0 if all were written, 1 if any failed, 2 for a usage error."""
    # The formats and the report load here, not with the parser: --help starts fast.
    from .files import BatchError, FileTask, report_sketches, run_files
    from .text import fix_table

    local_paths(args)
    pairs = report_problem(getattr(args, "report", None)) or plan_outputs(args)
    if isinstance(pairs, str):
        return usage_error(COMMAND, pairs)
    try:
        limits = limits_from_args(args)
    except LimitsFileError as error:
        return usage_error(COMMAND, str(error))
    for folder in args.inputs:
        if _found_nothing(folder, [source for source, _ in pairs]):
            print_warning(COMMAND, f"{folder}: no {FOLDER_KINDS} in this folder")
    tasks = [FileTask(source, target, args.threshold, args.lock_margin, args.strict,
                      follow_references=args.follow_references, limits=limits,
                      reorder=reorder_from_args(args),
                      sketches=report_sketches(args))
             for source, target in pairs]
    try:
        summaries = run_files(COMMAND, fix_file, tasks, args)
    except BatchError as error:
        return fail(COMMAND, str(error))
    if not args.json:
        print(fix_table(summaries))
    return ExitCode.FAILURE if any(s.failed for s in summaries) else ExitCode.OK
