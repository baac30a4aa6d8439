"""USD layer input and output: open a layer file (any encoding) and write one atomically.

The traversal that repairs a layer is :mod:`eulerfilter.usd.repair`; whole files (with what
they bring in) are :mod:`eulerfilter.usd.files`.
"""

from __future__ import annotations

import functools
import os
import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, ParamSpec, TypeVar, cast

from pxr import Sdf, Tf

from ..fileio import atomic_output, open_regular, private_folder
from .errors import UsdRepairError

if TYPE_CHECKING:
    from ..fileio import OutputGroup

#: File extensions USD reads and writes here (``.usd`` may hold either encoding).
#: File extensions USD reads and writes here (``.usd`` may hold either encoding).
USD_EXTENSIONS = (".usd", ".usda", ".usdc")


def is_usd_path(path: str | os.PathLike[str]) -> bool:
    """Tell whether ``path`` has a USD layer extension (``.usd``, ``.usda``, ``.usdc``).

    Examples
    --------
    >>> is_usd_path("shot/scene.USDA"), is_usd_path("walk.bvh")
    (True, False)
    """
    return Path(path).suffix.lower() in USD_EXTENSIONS


def _check_encoding(encoding) -> None:
    if encoding not in (None, "usda", "usdc"):
        raise ValueError(f"encoding: expected 'usda', 'usdc' or None, got {encoding!r}")


def _encoding(path: Path, encoding=None) -> str:
    """``"usdc"`` for a crate file, ``"usda"`` for text (a ``.usd`` may be either).

    ``encoding`` is what a file without a USD extension holds (the caller read its content).
    """
    suffix = path.suffix.lower()
    if suffix in (".usda", ".usdc"):
        return suffix[1:]
    if suffix != ".usd" and encoding is not None:
        return encoding
    with open_regular(path) as file:
        return "usdc" if file.read(8) == b"PXR-USDC" else "usda"


def _tf_message(exc: Exception) -> str:
    """Return the last reason of a Tf error, without the C++ function and source line."""
    try:
        text = str(exc).strip()
    except UnicodeError:  # USD quotes the offending line, whose bytes are not UTF-8
        return "the file holds text that is not UTF-8"
    if not text:
        return repr(exc)
    # "Error in 'function' at line N in file F : 'message'", the message perhaps over lines.
    reasons = re.findall(r"Error in .*? : '(.*?)'(?=\s*Error in |\s*$)", text, re.DOTALL)
    text = reasons[0] if reasons else text.splitlines()[-1]
    text = re.sub(r"pxrInternal_v\w+?__pxrReserved__::", "", text)
    return " ".join(text.split())


def read_layer(path: str | os.PathLike[str], *, encoding: str | None = None) -> Sdf.Layer:
    """Open a USD file as a new anonymous layer of its own (USD's layer registry untouched).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.usd``, ``.usda`` or ``.usdc`` file.
    encoding : {"usda", "usdc"}, optional
        For a file with another extension: read it as text (``"usda"``) or crate
        (``"usdc"``). Without it such a file is refused.

    Returns
    -------
    pxr.Sdf.Layer

    Raises
    ------
    OSError
        The file does not exist or cannot be read.
    UsdRepairError
        Not a USD extension, or USD cannot read the file (not USD, truncated, corrupt).

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "a.usda")
    >>> with open(path, "w") as file:
    ...     _ = file.write('#usda 1.0' + chr(10) + 'def Xform "A" {}' + chr(10))
    >>> layer = read_layer(path)
    >>> [str(prim.path) for prim in layer.rootPrims]
    ['/A']
    >>> os.rename(path, path[:-5] + ".scene")  # another extension: say what it holds
    >>> layer = read_layer(path[:-5] + ".scene", encoding="usda")
    >>> [str(prim.path) for prim in layer.rootPrims]
    ['/A']
    """
    path = Path(path)
    _check_encoding(encoding)
    if not is_usd_path(path) and encoding is None:
        got = path.suffix or "no extension"
        raise UsdRepairError(f"expected a .usd, .usda or .usdc file, got {got}", path=str(path))
    with open_regular(path):  # OSError with the file's name; a FIFO is refused, never read
        pass
    try:
        if is_usd_path(path):
            layer = Sdf.Layer.OpenAsAnonymous(str(path))
        else:
            layer = _open_as(path, cast(str, encoding))  # not USD's extension: given
    except Tf.ErrorException as exc:
        raise UsdRepairError(f"not a USD layer USD can read: {_tf_message(exc)}",
                             path=str(path)) from None
    if layer is None:
        raise UsdRepairError("not a USD layer USD can read", path=str(path))
    return layer


def _open_as(path: Path, encoding: str):
    """Open a file with a foreign extension as an in-memory layer of ``encoding``.

    USD picks the format by extension only, so the file is read through a link named
    ``layer.usda``/``layer.usdc`` (a copy where links are refused) in a private temporary
    folder, removed before returning.
    """
    with private_folder() as folder:
        alias = os.path.join(folder, "layer." + encoding)
        try:
            os.symlink(os.path.abspath(path), alias)
        except OSError:
            shutil.copyfile(path, alias)
        opened = Sdf.Layer.OpenAsAnonymous(alias)
        if opened is None:
            return None
        layer = Sdf.Layer.CreateAnonymous("." + encoding)
        layer.TransferContent(opened)  # every value read now, while the alias exists
        del opened
    return layer


def write_layer(layer: Sdf.Layer, path: str | os.PathLike[str], *, encoding: str | None = None,
                follow_links: bool = False, group: OutputGroup | None = None) -> None:
    """Write a layer to ``path`` atomically: a temporary file beside it, then a rename.

    The temporary file has the destination's extension (USD picks the format from it), so a
    reader never sees a partial file and a failure leaves ``path`` as it was.

    Parameters
    ----------
    layer : pxr.Sdf.Layer
    path : str or os.PathLike
        ``.usda`` is written as text, ``.usdc`` as crate, ``.usd`` as ``encoding``.
    encoding : {"usda", "usdc"}, optional
        For a ``.usd`` destination (default: USD's default, crate); needed for a
        destination with another extension (its temporary file is named ``.usda`` or
        ``.usdc``, then renamed to ``path``).
    follow_links : bool, optional
        Write through a symbolic link at ``path`` onto the file it names (an in-place
        repair); otherwise the link itself is replaced.
    group : eulerfilter.fileio.OutputGroup, optional
        Write aside only: the file is renamed into place when the group ends (all or
        nothing for several layers).

    Examples
    --------
    >>> import os, tempfile
    >>> from pxr import Sdf
    >>> layer = Sdf.Layer.CreateAnonymous()
    >>> _ = Sdf.CreatePrimInLayer(layer, "/A")
    >>> path = os.path.join(tempfile.mkdtemp(), "a.usd")
    >>> write_layer(layer, path, encoding="usda")
    >>> with open(path) as file:
    ...     file.read(5)
    '#usda'
    """
    target = Path(path)
    _check_encoding(encoding)
    if not is_usd_path(target) and encoding is None:
        raise UsdRepairError(f"expected a .usd, .usda or .usdc output, got "
                             f"{target.suffix or 'no extension'}", path=str(target))
    args = {"format": encoding} if encoding and target.suffix.lower() == ".usd" else {}
    # (Not USD's extension: the encoding was given, checked above.)
    suffix = target.suffix if is_usd_path(target) else "." + cast(str, encoding)
    # USD writes only to a path whose extension names the format: export into a private
    # folder, then move the bytes into place through the one atomic writer, which writes
    # through symbolic links, keeps the file mode and leaves no temporary file behind.
    with private_folder() as folder:
        exported = os.path.join(folder, "layer" + suffix)
        try:
            written = layer.Export(exported, args=args)
        except Tf.ErrorException as exc:
            raise UsdRepairError(f"USD could not write the layer: {_tf_message(exc)}",
                                 path=str(target)) from None
        if not written:
            raise UsdRepairError("USD could not write the layer", path=str(target))
        output = atomic_output if group is None else group.open
        with open(exported, "rb") as source, output(target, "wb",
                                                    follow_links=follow_links) as destination:
            shutil.copyfileobj(source, destination)


_P = ParamSpec("_P")
_T = TypeVar("_T")


def _usd_errors(function: Callable[_P, _T]) -> Callable[_P, _T]:
    """Turn what USD raises reading a bad file into a :class:`UsdRepairError` naming it.

    A Tf error or bytes that are not UTF-8: a bad input is never an internal error.
    """

    @functools.wraps(function)
    def guarded(path, *args, **kwargs):
        try:
            return function(path, *args, **kwargs)
        except Tf.ErrorException as exc:
            raise UsdRepairError(f"USD cannot read it: {_tf_message(exc)}",
                                 path=str(path)) from None
        except UnicodeError:
            raise UsdRepairError("the file holds text that is not UTF-8",
                                 path=str(path)) from None

    return cast("Callable[_P, _T]", guarded)  # the signature of ``function``
