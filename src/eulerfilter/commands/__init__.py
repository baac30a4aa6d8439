"""The application: one module per subcommand, with ``add_parser(subparsers)`` and ``run(args)``.

Subcommands: :mod:`.fix`, :mod:`.check`, :mod:`.plot`, :mod:`.convert`, :mod:`.demo`. What they
share lives in support modules that no library module imports: ``_common`` (exit codes, the
error format, argument types, the options of ``fix`` and ``check``), :mod:`.files` (the
per-file work of a batch), :mod:`.batch`, :mod:`.report`, :mod:`.tables` and
:mod:`.demo_motion`. See docs/architecture.md.
"""
