"""Cut the committed BVH excerpts in tests/data/bvh/ out of the full files in ../shared/data/bvh/.

Each excerpt keeps the file's bytes: the whole HIERARCHY, the ``Frames:`` line with only the count
replaced, ``Frame Time:``, then a contiguous range of frame lines exactly as they stand in the
source (line endings, spacing and number spelling untouched). Run from the repository root::

    python tests/data/make_excerpts.py ../shared/data/bvh

The ranges are chosen so that the events the tests rely on stay inside (see tests/data/README.md).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

# name: (first frame, frame count) in the source file's 0-based frame numbering.
EXCERPTS = {
    "cmu_cgspeed_01_01.bvh": (0, 150),
    "cmu_crlf_02_01.bvh": (0, 120),
    "cmu_crlf_05_06.bvh": (110, 200),
    "cmu_iclone_002_05.bvh": (310, 40),
    "cmu_iclone_005_06.bvh": (55, 125),
    "cmu_iclone_005_07.bvh": (190, 80),
    "cmu_iclone_005_19.bvh": (110, 100),
}

_FRAMES = re.compile(rb"^(Frames:[ \t]*)(\d+)", re.MULTILINE)


def cut(source: bytes, first: int, count: int) -> bytes:
    """Return ``source`` with only frames ``first .. first + count - 1`` kept."""
    lines = source.splitlines(keepends=True)
    frames_line = next(i for i, line in enumerate(lines) if line.startswith(b"Frames:"))
    data_start = frames_line + 2  # the Frame Time line follows the Frames line
    total = int(_FRAMES.match(lines[frames_line]).group(2))
    if first + count > total:
        raise ValueError(f"excerpt {first}+{count} exceeds the {total} frames of the source")
    header = lines[:frames_line] + [_FRAMES.sub(rb"\g<1>%d" % count, lines[frames_line], 1)]
    return b"".join(header + lines[frames_line + 1:data_start]
                    + lines[data_start + first:data_start + first + count])


def main(source_dir: str) -> None:
    target = Path(__file__).parent / "bvh"
    target.mkdir(exist_ok=True)
    for name, (first, count) in EXCERPTS.items():
        data = cut((Path(source_dir) / name).read_bytes(), first, count)
        (target / name).write_bytes(data)
        print(f"{name}: frames {first}-{first + count - 1}, {len(data)} bytes")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "../shared/data/bvh")
