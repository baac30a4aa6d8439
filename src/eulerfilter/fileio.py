r"""Safe file input and output, shared by the file formats and the command line.

The public front over two private modules: reading (regular files only, of a bounded size,
read in chunks so that a signal is handled between them) and atomic writing (the data goes
aside, then is renamed onto the destination at once; :class:`OutputGroup` writes several
files all or nothing). Every reader and writer of eulerfilter goes through these.

Examples
--------
>>> import pathlib, shutil, tempfile
>>> from eulerfilter.fileio import atomic_output, read_regular
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> with atomic_output(folder / "out.txt") as stream:
...     _ = stream.write("done\n")
>>> read_regular(folder / "out.txt")
b'done\n'
>>> shutil.rmtree(folder)
"""

from ._atomic import (
    OutputGroup,
    OutputWarning,
    atomic_output,
    folders_for,
    private_folder,
    remove_private_folders,
    remove_stale_temporaries,
)
from ._inputs import (
    MAX_LIMITS_BYTES,
    MAX_MOTION_BYTES,
    check_regular,
    not_regular,
    open_regular,
    read_regular,
)

__all__ = [
    "MAX_LIMITS_BYTES",
    "MAX_MOTION_BYTES",
    "OutputGroup",
    "OutputWarning",
    "atomic_output",
    "check_regular",
    "folders_for",
    "not_regular",
    "open_regular",
    "private_folder",
    "read_regular",
    "remove_private_folders",
    "remove_stale_temporaries",
]
