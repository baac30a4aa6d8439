"""Reading pictures back in the tests: a PNG's size from its header (no imaging library)."""

from __future__ import annotations

import os


def png_size(path: str | os.PathLike) -> tuple[int, int]:
    """Width and height in pixels of a PNG file, read from its IHDR chunk."""
    with open(path, "rb") as file:
        head = file.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise ValueError(f"{path}: not a PNG file")
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
