r"""The report of a whole batch (``check``/``fix --report R``): one HTML page, CSV or JSON.

The three forms hold the same facts, gathered file by file by :class:`LibraryReport` (or
all at once by :func:`report_facts`) from the summaries of :mod:`.report`:

- ``summary``: files, files checked, files flagged (``fix`` would change them; ``fix``:
  changed), joints, wraps, flips, real jumps, near-lock joint-frames, and the files not
  checked with the reason (the error line ``check`` prints);
- ``rows``: one per file and joint with something to report (a file with nothing to report,
  or not checked, has one row with an empty joint); ``fix`` adds the output, the channels and
  frames it changed and the steps it repaired.

The page (``.html``) is self-contained: its style, its few lines of script (click a column
head to sort) and its pictures (inline SVG: a flagged file's worst joints, USD rotate ops or
glTF channels before and after, from the summaries' ``sketches``) are inside it; it loads
nothing from the network and opens from disk. The CSV (``.csv``) is the rows; the JSON
(``.json``) is ``{"command", "summary", "files", "rows"}`` (``files``: one entry per file,
the totals of its rows). Every form is written with the atomic writer: a reader never sees
half a report.
"""

from __future__ import annotations

import csv
import html
import io
import json
import os

from ..fileio import atomic_output
from ._common import plural, printable
from .text import advice_sentence

#: The report forms, by the extension of the name given to ``--report``.
REPORT_FORMATS = {".html": "html", ".htm": "html", ".csv": "csv", ".json": "json"}

#: The columns of a row, in order (``fix`` adds :data:`FIX_COLUMNS` after ``status``).
COLUMNS = ("file", "format", "status", "reason", "frames", "joints", "joint", "seq", "wraps",
           "flips", "real_jumps", "near_lock_frames", "worst_step_before", "worst_step_after",
           "worst_wobble_before", "worst_wobble_after", "lock_clearance", "advice")
#: What ``fix`` adds: where it wrote, what it changed.
FIX_COLUMNS = ("output", "channels_changed", "frames_changed", "repaired_steps")


def report_format(path: str | os.PathLike) -> str:
    """Return ``"html"``, ``"csv"`` or ``"json"`` for a report's file name.

    Raises
    ------
    ValueError
        Another extension; the message says which are accepted.

    Examples
    --------
    >>> report_format("library.HTML"), report_format("out/r.csv")
    ('html', 'csv')
    >>> report_format("r.txt")
    Traceback (most recent call last):
    ValueError: expected a report name ending in .html, .csv or .json, got 'r.txt'
    """
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix not in REPORT_FORMATS:
        raise ValueError(f"expected a report name ending in .html, .csv or .json, got "
                         f"{os.fspath(path)!r}")
    return REPORT_FORMATS[suffix]


def _status(summary) -> str:
    if summary.failed:
        return "not checked"
    if not summary.needs_fix:
        return "ok"
    return "fixed" if summary.output is not None else "needs fix"


class LibraryReport:
    r"""The report of a batch, built one file at a time: :meth:`add` each result as it comes.

    It keeps, per file, only its entry, its rows and (flagged files) the page's section
    with its pictures, so a batch of any size can hand each summary over as the file
    completes and drop it. The report lists the files in input order: ``add`` takes the
    file's index in the batch (results may arrive in any order); without one, the order of
    the calls.

    Parameters
    ----------
    command : str, optional
        ``"check"`` or ``"fix"`` (``fix`` adds the columns of :data:`FIX_COLUMNS`).

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh, repair
    >>> from eulerfilter.commands.report import FileFailure, summarize
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
    ...                    "MOTION\nFrames: 2\nFrame Time: 0.01\n170 10 0\n-175 10 0\n")
    >>> report = LibraryReport("check")
    >>> report.add(FileFailure("b.bvh", "b.bvh:1: expected HIERARCHY", 1), index=1)
    >>> report.add(summarize(repair(motion), "a.bvh", sketches=3), index=0)
    >>> facts = report.facts()
    >>> [entry["file"] for entry in facts["files"]], facts["summary"]["flagged"]
    (['a.bvh', 'b.bvh'], 1)
    >>> report.html().count("<svg")
    1
    """

    def __init__(self, command: str = "check"):
        self.command = command
        self._entries: list[tuple[int, int, dict, list[dict], str]] = []
        self._totals = dict.fromkeys(("checked", "flagged", "joints", "wraps", "flips",
                                      "real_jumps", "near_lock_frames", "near_lock_joints",
                                      "channels_changed"), 0)

    def add(self, summary, index: int | None = None) -> None:
        """Add one file's result (FileSummary or FileFailure); ``index``: its place in the batch."""
        fix = self.command == "fix"
        entry, rows = _file_facts(summary, fix)
        section = ""
        if not summary.failed:
            totals = self._totals
            totals["checked"] += 1
            totals["flagged"] += bool(summary.needs_fix)
            totals["joints"] += summary.joints
            totals["wraps"] += summary.wraps
            totals["flips"] += summary.flips
            totals["real_jumps"] += len(summary.real_jumps)
            totals["near_lock_frames"] += sum(j.near_lock_frames for j in summary.joint_details)
            totals["near_lock_joints"] += len(summary.near_lock_joints)
            totals["channels_changed"] += summary.channels_changed
            if summary.needs_fix:
                section = _flagged_section(summary)
        order = len(self._entries)
        self._entries.append((order if index is None else index, order, entry, rows, section))

    def _sorted(self):
        return sorted(self._entries, key=lambda item: item[:2])

    def facts(self) -> dict:
        """Return the facts so far: ``{"command", "summary", "files", "rows"}`` (JSON-ready)."""
        entries = self._sorted()
        totals = self._totals
        summary: dict = {"files": len(entries)}
        summary.update((key, totals[key]) for key in (
            "checked", "flagged", "joints", "wraps", "flips", "real_jumps", "near_lock_frames",
            "near_lock_joints"))
        summary["not_checked"] = [{"file": entry["file"], "reason": entry["reason"]}
                                  for _, _, entry, _, _ in entries
                                  if entry["status"] == "not checked"]
        if self.command == "fix":
            summary["changed"] = totals["flagged"]
            summary["channels_changed"] = totals["channels_changed"]
        return {"command": self.command, "summary": summary,
                "files": [entry for _, _, entry, _, _ in entries],
                "rows": [row for _, _, _, rows, _ in entries for row in rows]}

    def html(self, title: str | None = None) -> str:
        """Return the page so far (:func:`report_html`)."""
        return _page(self.facts(), [s for *_, s in self._sorted() if s], title)

    def write(self, path: str | os.PathLike) -> dict:
        """Write the report so far to ``path`` in the form its extension names; return the facts.

        Raises ``ValueError`` for an extension that names no report form and ``OSError`` when
        it cannot be written (nothing is left half-written).

        Examples
        --------
        >>> import json, pathlib, tempfile
        >>> from eulerfilter.commands.report import FileFailure
        >>> report = LibraryReport("check")
        >>> report.add(FileFailure("gone.bvh", "gone.bvh: No such file or directory"))
        >>> path = pathlib.Path(tempfile.mkdtemp()) / "r.json"
        >>> report.write(path)["summary"]["files"], json.loads(path.read_text())["command"]
        (1, 'check')
        """
        kind = report_format(path)
        facts = self.facts()
        text = {"html": lambda: _page(facts, [s for *_, s in self._sorted() if s]),
                "csv": lambda: report_csv(facts), "json": lambda: report_json(facts)}[kind]()
        with atomic_output(path, "w", encoding="utf-8", newline="") as file:
            file.write(text)
        return facts


def _file_facts(summary, fix: bool) -> tuple[dict, list[dict]]:
    """One file's entry and its rows (see :func:`report_facts`)."""
    base = {"file": printable(summary.file), "format": getattr(summary, "format", ""),
            "status": _status(summary), "reason": ""}
    if fix:
        base["output"] = ""
    if summary.failed:
        base["reason"] = printable(summary.message)
        return _fill_file(base, fix), [_fill(base, fix)]
    base.update(frames=summary.frames, joints=summary.joints)
    if fix:
        base.update(output=printable(summary.output or ""),
                    channels_changed=summary.channels_changed,
                    frames_changed=summary.frames_changed)
    entry = _fill_file({
        **base, "wraps": summary.wraps, "flips": summary.flips,
        "real_jumps": len(summary.real_jumps),
        "near_lock_frames": sum(j.near_lock_frames for j in summary.joint_details),
        "worst_step_before": summary.worst_step_before,
        "worst_step_after": summary.worst_step_after,
        "worst_wobble_before": _measured(summary.worst_wobble_before),
        "worst_wobble_after": _measured(summary.worst_wobble_after)}, fix)
    rows = []
    for joint in summary.joint_details or (None,):
        row = dict(base)
        if joint is not None:
            row.update(joint=joint.name, seq=joint.seq or "", wraps=len(joint.wrap_frames),
                       flips=len(joint.flip_frames), real_jumps=len(joint.real_jumps),
                       near_lock_frames=joint.near_lock_frames,
                       worst_step_before=joint.worst_step_before,
                       worst_step_after=joint.worst_step_after,
                       worst_wobble_before=_measured(joint.worst_wobble_before),
                       worst_wobble_after=_measured(joint.worst_wobble_after),
                       lock_clearance=_measured(joint.lock_clearance),
                       advice=advice_text(joint))
            if fix:
                row["repaired_steps"] = len(joint.repaired_steps)
        rows.append(_fill(row, fix))
    return entry, rows


def report_facts(summaries, command: str = "check") -> dict:
    r"""Return the facts of a batch: ``{"command", "summary", "files", "rows"}`` (JSON-ready).

    All at once what :class:`LibraryReport` gathers file by file.

    Parameters
    ----------
    summaries : sequence of FileSummary or FileFailure
        What ``check_file`` or ``fix_file`` returned, input order.
    command : str, optional
        ``"check"`` or ``"fix"`` (``fix`` adds the columns of :data:`FIX_COLUMNS`).

    Returns
    -------
    dict
        See the module docstring.

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh, repair
    >>> from eulerfilter.commands.report import FileFailure, summarize
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
    ...                    "MOTION\nFrames: 2\nFrame Time: 0.01\n170 10 0\n-175 10 0\n")
    >>> facts = report_facts([summarize(repair(motion), "a.bvh"),
    ...                       FileFailure("b.bvh", "b.bvh:1: expected HIERARCHY", 1)])
    >>> summary = facts["summary"]
    >>> summary["files"], summary["flagged"], summary["wraps"], summary["not_checked"]
    (2, 1, 1, [{'file': 'b.bvh', 'reason': 'b.bvh:1: expected HIERARCHY'}])
    >>> [(row["file"], row["joint"], row["wraps"]) for row in facts["rows"]]
    [('a.bvh', 'Hips', 1), ('b.bvh', '', '')]
    """
    return _gathered(summaries, command).facts()


def _gathered(summaries, command: str) -> LibraryReport:
    report = LibraryReport(command)
    for summary in summaries:
        report.add(summary)
    return report


def _measured(value):
    """Return a measure for a cell: the number, or "" where not measured (USD, glTF)."""
    return "" if value is None else value


def advice_text(joint) -> str:
    """Return ``check``'s rotation-order advice for an advised joint, or "" elsewhere.

    The sentence of ``check``'s ``order`` line (:func:`.text.advice_sentence`, the one
    function that words it), without the joint's name: the CSV's ``advice`` column and the
    page's advice list.

    Examples
    --------
    >>> from eulerfilter.commands.report import JointSummary
    >>> arm = JointSummary("Arm", "ZYX", (), (), (), (), 0, 1.0, 1.0, worst_wobble_before=6.3,
    ...                    worst_wobble_after=6.3, lock_clearance=8.3, advice=("XZY", 4.1),
    ...                    advised=True, advice_wobbles=(("ZYX", 6.3), ("XZY", 0.4)))
    >>> advice_text(arm)
    'ZYX wobbles 6.3 deg; XZY 0.4 deg (4.1 deg from lock)'
    >>> from types import SimpleNamespace
    >>> advice_text(SimpleNamespace(seq="ZXY", advice=("XZY", 79.2), advised=False))
    ''
    """
    if getattr(joint, "advice", None) is None or not getattr(joint, "advised", False):
        return ""
    return advice_sentence(joint) or ""


def _columns(fix: bool) -> tuple[str, ...]:
    at = COLUMNS.index("status") + 1
    return COLUMNS[:at] + (("reason", "output") if fix else ("reason",)) + COLUMNS[at + 1:] + (
        FIX_COLUMNS[1:] if fix else ())


#: The keys of a file's facts (``fix`` adds the output and what it changed).
FILE_COLUMNS = ("file", "format", "status", "reason", "frames", "joints", "wraps", "flips",
                "real_jumps", "near_lock_frames", "worst_step_before", "worst_step_after",
                "worst_wobble_before", "worst_wobble_after")


def _fill_file(row: dict, fix: bool) -> dict:
    columns = FILE_COLUMNS + (("output", "channels_changed", "frames_changed") if fix else ())
    return {column: row.get(column, "") for column in columns}


def _fill(row: dict, fix: bool) -> dict:
    return {column: row.get(column, "") for column in _columns(fix)}


def report_csv(facts: dict) -> str:
    r"""Return the rows of :func:`report_facts` as CSV text (a header line first).

    Examples
    --------
    >>> from eulerfilter.commands.report import FileFailure
    >>> header, row = report_csv(report_facts([FileFailure("b.bvh", "b.bvh: gone")])).splitlines()
    >>> header.split(",")[:8]
    ['file', 'format', 'status', 'reason', 'frames', 'joints', 'joint', 'seq']
    >>> row
    'b.bvh,,not checked,b.bvh: gone,,,,,,,,,,,,,,'
    """
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=_columns(facts["command"] == "fix"),
                            lineterminator="\n")
    writer.writeheader()
    writer.writerows(facts["rows"])
    return out.getvalue()


def report_json(facts: dict) -> str:
    """Return :func:`report_facts` as JSON text.

    Examples
    --------
    >>> json.loads(report_json(report_facts([])))["summary"]["files"]
    0
    """
    return json.dumps(facts, indent=2) + "\n"


_STYLE = """
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222}
h1{font-size:1.4em}h2{font-size:1.15em;margin-top:1.6em}
.cards{display:flex;flex-wrap:wrap;gap:.6em}
.card{border:1px solid #ccc;border-radius:6px;padding:.4em .8em;min-width:7em}
.card b{display:block;font-size:1.5em}
table{border-collapse:collapse;font-size:13px}
th,td{border:1px solid #ddd;padding:2px 6px;text-align:left;white-space:nowrap}
th{background:#f3f3f3;cursor:pointer;user-select:none}
td.n{text-align:right;font-variant-numeric:tabular-nums}
tr.flagged td:first-child{border-left:4px solid #d33}
tr.failed td{color:#a00}
.sketch{display:inline-block;margin:0 1em 1em 0;vertical-align:top}
.sketch svg{border:1px solid #ddd;background:#fff}
.legend span{display:inline-block;width:1em;height:3px;margin:0 .3em .2em .6em}
"""

_SCRIPT = """
document.querySelectorAll('table.sortable').forEach(function(table){
  table.querySelectorAll('th').forEach(function(th, column){
    th.addEventListener('click', function(){
      var body = table.tBodies[0], rows = Array.from(body.rows);
      var up = th.dataset.order !== 'up'; th.dataset.order = up ? 'up' : 'down';
      rows.sort(function(a, b){
        var x = a.cells[column].dataset.v ?? a.cells[column].textContent;
        var y = b.cells[column].dataset.v ?? b.cells[column].textContent;
        var nx = parseFloat(x), ny = parseFloat(y);
        var c = (!isNaN(nx) && !isNaN(ny)) ? nx - ny : String(x).localeCompare(String(y));
        return up ? c : -c;
      });
      rows.forEach(function(row){ body.appendChild(row); });
    });
  });
});
"""

#: Colours of the rotation channels in the pictures (first, second, third; a quaternion's w).
_COLOURS = ("#d62728", "#2ca02c", "#1f77b4", "#7f7f7f")
_LABELS = {"summary": "Summary", "files": "files", "checked": "checked", "flagged": "flagged",
           "joints": "joints", "wraps": "360-degree wraps", "flips": "180-degree flips",
           "real_jumps": "real jumps", "near_lock_frames": "near-lock joint-frames",
           "changed": "files changed", "channels_changed": "channels changed"}


def _svg(sketch, width: int = 260, height: int = 120) -> str:
    """Two small panels, before and after, of one joint's rotation channels (degrees)."""
    values = [v for rows in (sketch.before, sketch.after) for row in rows for v in row]
    low, high = min(values), max(values)
    span = (high - low) or 1.0
    frames = sketch.frames
    first, last = frames[0], frames[-1] if frames[-1] != frames[0] else frames[0] + 1
    panel = width // 2
    parts = []
    for index, (title, rows) in enumerate((("before", sketch.before), ("after", sketch.after))):
        left = index * panel
        parts.append(f'<text x="{left + 4}" y="12" font-size="10">{title}</text>')
        for colour, row in zip(_COLOURS, rows, strict=False):
            points = " ".join(
                f"{left + 4 + (panel - 8) * (f - first) / (last - first):.1f},"
                f"{height - 4 - (height - 20) * (v - low) / span:.1f}"
                for f, v in zip(frames, row, strict=True))
            parts.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1" '
                         f'points="{points}"/>')
    parts.append(f'<line x1="{panel}" y1="0" x2="{panel}" y2="{height}" stroke="#ccc"/>')
    name = html.escape(f"{sketch.joint} ({sketch.seq or 'partial'})")
    quaternion = sketch.seq == "xyzw"  # glTF keys: components, not degrees
    span_text = (f"{low:.2f} to {high:.2f}" if quaternion
                 else f"{low:.0f} to {high:.0f} deg") + f", {sketch.unit}"
    return (f'<div class="sketch"><div>{name}: {span_text} '
            f'{frames[0]}-{frames[-1]}</div><svg xmlns="http://www.w3.org/2000/svg" '
            f'width="{width}" height="{height}" role="img" aria-label="{name} before and after">'
            + "".join(parts) + "</svg></div>")


def _cell(value) -> str:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        text = f"{value:.1f}" if isinstance(value, float) else str(value)
        return f'<td class="n" data-v="{value}">{text}</td>'
    return f"<td>{html.escape(str(value))}</td>"


def _table(rows, columns, cls: str = "sortable") -> str:
    head = "".join(f"<th>{html.escape(c.replace('_', ' '))}</th>" for c in columns)
    body = []
    for row in rows:
        kind = {"not checked": "failed", "needs fix": "flagged", "fixed": "flagged"}.get(
            row.get("status"), "")
        body.append(f'<tr class="{kind}">' + "".join(_cell(row[c]) for c in columns) + "</tr>")
    return (f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>'
            + "".join(body) + "</tbody></table>")


def report_html(facts: dict, summaries=(), title: str | None = None) -> str:
    """Return the self-contained page of a batch: summary, sortable tables, pictures.

    Parameters
    ----------
    facts : dict
        From :func:`report_facts`.
    summaries : sequence, optional
        The summaries the facts came from: the flagged files' sections (their wobble,
        advice and pictures, from their ``sketches``) come from them.
    title : str, optional
        The page's title.

    Examples
    --------
    >>> page = report_html(report_facts([]))
    >>> page.startswith("<!DOCTYPE html>"), "http" in page.replace("http://www.w3.org", "")
    (True, False)
    """
    return _page(facts, [_flagged_section(s) for s in summaries
                         if not s.failed and s.needs_fix], title)


def _flagged_section(item) -> str:
    """Return the page's section of a flagged file: its steps, wobble, advice, pictures."""
    parts = [f'<h3 class="flagged-file">{html.escape(printable(item.file))}</h3>'
             f"<p>worst one-frame step {item.worst_step_before:.1f} deg, after the "
             f"repair {item.worst_step_after:.1f} deg; {plural(item.wraps, 'wrap')}, "
             f"{plural(item.flips, 'flip')}, {plural(len(item.real_jumps), 'real jump')}"
             "</p>"]
    wobble = item.worst_wobble_before
    if wobble is not None:
        parts.append(f'<p class="wobble">worst wobble {wobble:.1f} deg, after the repair '
                     f"{item.worst_wobble_after:.1f} deg</p>")
    advised = [(joint.name, advice_text(joint))
               for joint in item.joint_details if advice_text(joint)]
    if advised:
        parts.append('<ul class="advice">' + "".join(
            f"<li>{html.escape(printable(name))}: {html.escape(text)}</li>"
            for name, text in advised) + "</ul>")
    parts += [_svg(sketch) for sketch in item.sketches]
    return "\n".join(parts)


def _page(facts: dict, flagged: list[str], title: str | None = None) -> str:
    """Return the page of :func:`report_html`, the flagged files' sections given."""
    command = facts["command"]
    summary = facts["summary"]
    title = title or f"eulerfilter {command}: {summary['files']} files"
    cards = "".join(
        f'<div class="card" id="count-{key}"><b>{summary[key]}</b>{_LABELS[key]}</div>'
        for key in ("files", "checked", "flagged", "joints", "wraps", "flips", "real_jumps",
                    "near_lock_frames", "changed", "channels_changed") if key in summary)
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>", f'<div class="cards">{cards}</div>']
    failed = summary["not_checked"]
    parts.append(f'<h2 id="not-checked">Files not checked ({len(failed)})</h2>')
    if failed:
        parts.append("<ul>" + "".join(f"<li><code>{html.escape(item['file'])}</code>: "
                                      f"{html.escape(item['reason'])}</li>" for item in failed)
                     + "</ul>")
    else:
        parts.append("<p>Every file was checked.</p>")
    files = facts["files"]
    file_columns = ["file", "format", "status", "frames", "joints", "wraps", "flips",
                    "real_jumps", "near_lock_frames", "worst_step_before", "worst_step_after",
                    "worst_wobble_before", "worst_wobble_after"]
    if command == "fix":
        file_columns += ["channels_changed", "frames_changed", "output"]
    parts.append(f'<h2 id="files">Files ({len(files)})</h2>'
                 '<p>Click a column head to sort.</p>'
                 + _table(files, file_columns))
    parts.append(f'<h2 id="flagged">Flagged files ({len(flagged)})</h2>')
    legend = "".join(f'<span style="background:{c}"></span>channel {i + 1}'
                     for i, c in enumerate(_COLOURS[:3])) + (
        f'<span style="background:{_COLOURS[3]}"></span>(glTF: x, y, z, w)')
    if flagged:
        parts.append(f'<p class="legend">Worst joints, before and after: {legend}</p>')
    parts += flagged
    joint_rows = [row for row in facts["rows"] if row["joint"]]
    columns = [c for c in _columns(command == "fix") if c not in ("reason", "frames", "joints",
                                                                  "output")]
    parts.append(f'<h2 id="joints">Joints ({len(joint_rows)})</h2>'
                 + _table(joint_rows, columns))
    parts.append(f"<script>{_SCRIPT}</script></body></html>")
    return "\n".join(parts) + "\n"


def write_report(path: str | os.PathLike, summaries, command: str = "check") -> dict:
    """Write the report of a batch to ``path``, in the form its extension names.

    Parameters
    ----------
    path : str or os.PathLike
        ``*.html``, ``*.csv`` or ``*.json`` (:func:`report_format`).
    summaries : sequence of FileSummary or FileFailure
        The batch's summaries, input order.
    command : str, optional
        ``"check"`` or ``"fix"``.

    Returns
    -------
    dict
        The facts written (:func:`report_facts`).

    Raises
    ------
    ValueError
        An extension that names no report form.
    OSError
        The report cannot be written (nothing is left half-written).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "r.json"
    >>> write_report(path, [])["summary"]["files"], json.loads(path.read_text())["rows"]
    (0, [])
    """
    return _gathered(summaries, command).write(path)
