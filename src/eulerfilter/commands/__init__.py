"""The application: one module per subcommand, with ``add_parser(subparsers)`` and ``run(args)``.

Subcommands: :mod:`.fix`, :mod:`.check`, :mod:`.plot`, :mod:`.convert`, :mod:`.demo`. What they
share lives in support modules that no library module imports: ``_common`` (exit codes, the
error format, argument types, the options of ``fix`` and ``check``), :mod:`.files` (the
per-file work of a batch), :mod:`.batch`, :mod:`.report`, :mod:`.tables` and
:mod:`.demo_motion`. See docs/architecture.md.

A command's module is imported only when that command is named (``eulerfilter --help`` lists
them from :data:`SUMMARIES`), and it imports the formats and the report when it runs, not when
its parser is built.
"""

#: Each subcommand's one-line help, in the order ``eulerfilter --help`` lists them.
SUMMARIES = {
    "fix": "repair BVH, USD and glTF files: no 360-degree wraps, no 180-degree flips",
    "check": "report wraps, flips, real jumps and near-lock joints; exit 1 if fix would change",
    "plot": "draw rotation curves before and after repair (BVH, USD; PNG, SVG, PDF...)",
    "convert": "convert CSV/NPY tables of rotations to continuous Euler curves or quaternions",
    "demo": "make a synthetic motion full of flips, repair it and draw before/after",
}
