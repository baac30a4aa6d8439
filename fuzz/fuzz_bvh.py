"""Fuzz the BVH reader and repair: mutated real and synthetic files through parse, repair, write.

Every input must either be refused with a :class:`~eulerfilter.bvh.BvhError` that names the
file and a line, or parse and then satisfy the invariants of ``eulerfilter fix``:

- the parsed motion keeps the input bytes, its values are finite and are what the frame lines'
  tokens read as (the fast numpy reader agrees with the line-by-line grammar);
- repair raises nothing but ``BvhError`` (file and line); its output keeps every byte except the
  changed rotation tokens, keeps each joint-frame's rotation to 1e-6 degrees, stays within the
  reader's bound, and is its own repair, byte for byte (``fix`` is idempotent).

Run it longer than the test suite does::

    .venv/bin/python fuzz/fuzz_bvh.py --seconds 600            # ten minutes, seed 0
    .venv/bin/python fuzz/fuzz_bvh.py --seconds 3600 --seed 7  # another stream of inputs

A failing input is written to ``--crash-dir`` (default ``fuzz/crashes``) and the run exits 1;
``python fuzz/fuzz_bvh.py --replay FILE`` checks one saved input again.
"""

from __future__ import annotations

import argparse
import random
import re
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from eulerfilter import euler_to_quat
from eulerfilter.bvh import BvhError, parse_bvh, repair
from eulerfilter.bvh.channels import padded_seq
from eulerfilter.bvh.parse import NUMBER, _Header
from eulerfilter.bvh.repair import ROTATION_TOL_DEG, rotation_distance

MAX_ANGLE = 1e8
HERE = Path(__file__).resolve().parent
EXCERPTS = HERE.parent / "tests" / "data" / "bvh"
SOURCE = "fuzz.bvh"
_TOKEN = re.compile(rb"[^ \t\r\n\x0b\x0c]+")

#: Words worth inserting: numbers at the interesting places, keywords, non-ASCII digits.
DICTIONARY = [
    b"0", b"90", b"-90", b"90.0", b"180", b"-180", b"179.5", b"-179.5", b"360", b"540",
    b"99999999", b"-99999999", b"100000000", b"100000001", b"1e8", b"1e400", b"nan", b"inf",
    b"-0", b".5", b"5.", b"+1", b"1e-300", b"1_0", "\u0661\u0662".encode(), "\uff11".encode(),
    b"{", b"}", b"ROOT", b"JOINT", b"End", b"Site", b"OFFSET", b"CHANNELS", b"MOTION",
    b"HIERARCHY", b"Frames:", b"Frame", b"Time:", b"3", b"6", b"7", b"9" * 5000,
    b"Xrotation", b"Yrotation", b"Zrotation", b"Xposition", b"Wrotation", b"\xc9paule",
    b"\x00", b"\xff\xfe", b"\r", b"\x0c",
]


def synthetic_seeds() -> list[bytes]:
    """Small files that reach the corners: locks with integer tokens, mixed layouts."""
    lock = (
        "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Yrotation Xrotation\n"
        "\tJOINT Arm\n\t{\n\t\tOFFSET 0 1 0\n\t\tCHANNELS 2 Xrotation Zrotation\n"
        "\t\tJOINT Hand\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t\tCHANNELS 1 Yrotation\n"
        "\t\t\tEnd Site\n\t\t\t{\n\t\t\t\tOFFSET 0 1 0\n\t\t\t}\n\t\t}\n\t}\n}\n"
        "MOTION\nFrames: 5\nFrame Time: 0.033333\n"
        "-91.106188 13.064686 90 10 20 30\n90 90 -10.713526 179 -179 -170\n"
        "90 90 90 -179 179 175\n-170 91 10 0 0 -175\n175 -89.5 -3 360 -360 181\n"
    )
    mixed = (
        "HIERARCHY\r\nROOT Root\r\n{\r\n  OFFSET 0 0 0\r\n"
        "  CHANNELS 6 Xposition Zrotation Yposition Xrotation Zposition Yrotation\r\n"
        "  JOINT \xc9paule\r\n  {\r\n    OFFSET 0 1 0\r\n"
        "    CHANNELS 3 Yrotation Xrotation Zrotation\r\n"
        "    End Site\r\n    {\r\n      OFFSET 0 1 0\r\n    }\r\n  }\r\n}\r\n"
        "MOTION\r\nFrames: 4\r\nFrame Time: .0083333\r\n"
        "1 170.25 2 10.5 3 -5 170 10 -170\r\n1 -175.5 2 10.5 3 -5 -10 170 10\r\n"
        "1 -160 2 80 3 5 -190 20 180\r\n1 200 2 100 3 -185 -5 -20 0\r\n"
    )
    return [lock.encode(), mixed.encode("latin-1")]


def excerpt_seeds(frames: int = 40) -> list[bytes]:
    """Return the committed real excerpts, each cut to its hierarchy and ``frames`` frame lines."""
    seeds = []
    for path in sorted(EXCERPTS.glob("*.bvh")):
        data = path.read_bytes()
        motion = parse_bvh(data, source=path.name)
        end = int(motion.frame_spans[frames - 1, 1]) + 1
        head = data[: motion.data_start]
        head = re.sub(rb"Frames:[ \t]*\d+", b"Frames: %d" % frames, head)
        seeds.append(head + data[motion.data_start : end])
    return seeds


# -- mutations --------------------------------------------------------------------------------
def _tokens(data: bytes) -> list[tuple[int, int]]:
    return [m.span() for m in _TOKEN.finditer(data)]


def _lines(data: bytes) -> list[tuple[int, int]]:
    spans, start = [], 0
    for match in re.finditer(rb"\n", data):
        spans.append((start, match.end()))
        start = match.end()
    if start < len(data):
        spans.append((start, len(data)))
    return spans


def _numeric_change(token: bytes, rng: random.Random) -> bytes:
    """Return a plausible flip or wrap of one number: +-180, +-360, negated, or a lock."""
    try:
        value = float(token)
    except ValueError:
        return token
    choice = rng.choice([180.0, -180.0, 360.0, -360.0, None, "lock"])
    if choice is None:
        value = -value
    elif choice == "lock":
        value = rng.choice([90.0, -90.0])
    else:
        value += choice
    decimals = len(token.partition(b".")[2]) if b"e" not in token.lower() else 6
    return b"%.*f" % (decimals, value)


def mutate(data: bytes, rng: random.Random) -> bytes:
    """Apply one to four random edits: tokens, lines, line endings, inserted bytes."""
    if not data:
        return rng.choice(DICTIONARY)
    for _ in range(rng.randint(1, 4)):
        # Flips and wraps of numbers (kind 3) keep the file readable: give them more weight.
        kind = rng.choice([0, 1, 2, 3, 3, 3, 3, 3, 3, 4, 5, 6, 7, 8, 9])
        tokens = _tokens(data)
        lines = _lines(data)
        if kind <= 2 and tokens:
            start, end = rng.choice(tokens)
            if kind == 0:  # delete a token
                data = data[:start] + data[end:]
            elif kind == 1:  # duplicate a token
                data = data[:end] + b" " + data[start:end] + data[end:]
            else:  # replace it
                data = data[:start] + rng.choice(DICTIONARY) + data[end:]
        elif kind == 3 and tokens:  # flip or wrap a number (a repair to make)
            start, end = rng.choice(tokens[len(tokens) // 2 :])
            data = data[:start] + _numeric_change(data[start:end], rng) + data[end:]
        elif kind == 4 and lines:  # delete a line
            start, end = rng.choice(lines)
            data = data[:start] + data[end:]
        elif kind == 5 and lines:  # duplicate a line
            start, end = rng.choice(lines)
            data = data[:end] + data[start:end] + data[end:]
        elif kind == 6:  # change the line endings
            data = rng.choice([
                data.replace(b"\r\n", b"\n"),
                data.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n"),
                data.replace(b"\r\n", b"\n").replace(b"\n", b"\r"),
            ])
        elif kind == 7:  # insert random bytes
            at = rng.randrange(len(data) + 1)
            noise = bytes(rng.randrange(256) for _ in range(rng.randint(1, 4)))
            data = data[:at] + noise + data[at:]
        elif kind == 8:  # the Frames: count off by some
            data = re.sub(
                rb"Frames:([ \t]*)(\d+)",
                lambda m: b"Frames:%s%d" % (m.group(1), max(0, int(m.group(2)) + rng.choice(
                    [-2, -1, 1, 2]))),
                data,
                count=1,
            )
        else:  # truncate
            data = data[: rng.randrange(len(data) + 1)]
    return data


# -- the invariants ---------------------------------------------------------------------------
class Failure(AssertionError):
    """An input that breaks an invariant."""


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise Failure(message)


def _check_error(error: BvhError, data: bytes) -> None:
    _require(error.path == SOURCE, f"BvhError names {error.path!r}, not the file")
    _require(isinstance(error.line, int), f"BvhError has no line: {error}")
    _require(1 <= error.line <= data.count(b"\n") + 2, f"line {error.line} is not in the file")
    _require(len(str(error)) < 600, f"message of {len(str(error))} characters")


def _rotation_error(before: np.ndarray, after: np.ndarray, joint) -> float:
    count = len(joint.rotation_columns)
    if not count or not len(before):
        return 0.0
    a = np.zeros((len(before), 3))
    b = np.zeros((len(before), 3))
    a[:, :count] = before[:, list(joint.rotation_columns)]
    b[:, :count] = after[:, list(joint.rotation_columns)]
    seq = padded_seq(joint.channels)
    distance = rotation_distance(euler_to_quat(a, seq, degrees=True),
                                 euler_to_quat(b, seq, degrees=True))
    return float(distance.max())


def _joint_fields(joint) -> tuple:
    return (joint.name, joint.index, joint.parent, joint.offset, joint.channels, joint.columns,
            joint.rotation_columns, joint.seq, joint.end_site, joint.line)


def check_one(data: bytes) -> str:
    """Run one input through parse, repair and re-repair; return what happened.

    Returns ``"refused"`` (a clean ``BvhError`` from the reader), ``"unrepairable"`` (a
    clean ``BvhError`` from repair), ``"clean"`` (nothing to change) or ``"repaired"``.
    Raises :class:`Failure` for a broken invariant; any other exception is a bug too.
    """
    try:
        motion = parse_bvh(data, source=SOURCE)
    except BvhError as error:
        _check_error(error, data)
        return "refused"
    _require(motion.data == data, "the parsed motion does not keep the input bytes")
    values = motion.values
    _require(values.shape == (motion.frame_count, motion.channel_count), "table shape")
    _require(bool(np.isfinite(values).all()), "non-finite value parsed")
    for frame, (start, end) in enumerate(motion.frame_spans.tolist()):
        tokens = data[start:end].split()
        _require(all(NUMBER.match(t) for t in tokens), f"frame {frame}: a token is no number")
        _require([float(t) for t in tokens] == values[frame].tolist(),
                 f"frame {frame}: values differ from the line's tokens")
    _require(len(motion.warnings) <= 1, "more than one warning")
    # The plain-layout fast path of the hierarchy must agree with the token grammar.
    reference = _Header(data, SOURCE, fast=False)
    joints, columns = reference.hierarchy()
    _require(columns == motion.channel_count, "fast and token hierarchy: channel counts")
    _require([_joint_fields(j) for j in joints] == [_joint_fields(j) for j in motion.joints],
             "fast and token hierarchy: joints differ")
    try:
        result = repair(motion)
    except BvhError as error:
        _check_error(error, data)
        _require("beyond" in error.reason, f"repair refused a parsed file: {error}")
        return "unrepairable"
    out = result.data
    again_motion = parse_bvh(out, source=SOURCE)
    _require(again_motion.warnings == motion.warnings, "warnings changed")
    _require(out[: motion.data_start] == data[: motion.data_start], "header bytes changed")
    body_in, body_out = data[motion.data_start :], out[motion.data_start :]
    tokens_in, tokens_out = _TOKEN.findall(body_in), _TOKEN.findall(body_out)
    _require(_TOKEN.split(body_in) == _TOKEN.split(body_out), "bytes between tokens changed")
    differs = np.array([a != b for a, b in zip(tokens_in, tokens_out, strict=True)], dtype=bool)
    _require(np.array_equal(differs, result.changed.ravel()), "changed tokens != changed mask")
    rotation = np.zeros(motion.channel_count, dtype=bool)
    for joint in motion.joints:
        rotation[list(joint.rotation_columns)] = True
    _require(not result.changed[:, ~rotation].any(), "a position value changed")
    _require(np.array_equal(again_motion.values, result.motion.values), "values != their text")
    _require(bool((np.abs(result.motion.values[:, rotation]) <= MAX_ANGLE).all()),
             "repair wrote a value beyond the bound")
    worst = max(_rotation_error(values, result.motion.values, j) for j in motion.joints)
    _require(worst <= ROTATION_TOL_DEG * (1 + 1e-9), f"rotation moved by {worst} degrees")
    second = repair(again_motion)
    _require(not second.needs_fix, "the repaired file needs a fix again")
    _require(second.data == out, "a second repair changes the bytes")
    return "repaired" if result.needs_fix else "clean"


def run(seconds: float, seed: int = 0, crash_dir: Path | None = None,
        max_inputs: int | None = None) -> dict[str, int]:
    """Fuzz for ``seconds`` (or ``max_inputs``); return the count of each outcome.

    The first failing input is saved to ``crash_dir`` (if given) and re-raised.
    """
    rng = random.Random(seed)
    seeds = synthetic_seeds() + excerpt_seeds()
    counts = {"refused": 0, "unrepairable": 0, "clean": 0, "repaired": 0}
    for data in seeds:  # the seeds themselves must pass
        counts[check_one(data)] += 1
    deadline = time.monotonic() + seconds
    done = 0
    while time.monotonic() < deadline and (max_inputs is None or done < max_inputs):
        data = mutate(rng.choice(seeds), rng)
        try:
            counts[check_one(data)] += 1
        except Exception:
            if crash_dir is not None:
                crash_dir.mkdir(parents=True, exist_ok=True)
                path = crash_dir / f"crash-{seed}-{done}.bvh"
                path.write_bytes(data)
                print(f"failing input saved to {path}", file=sys.stderr)
            raise
        done += 1
    return counts


def main(argv=None) -> int:
    """Run the fuzzer from the command line; exit 1 on the first failing input."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="how long to run")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the mutations")
    parser.add_argument("--crash-dir", type=Path, default=HERE / "crashes",
                        help="where a failing input is saved")
    parser.add_argument("--replay", type=Path, help="check one saved input and exit")
    args = parser.parse_args(argv)
    if args.replay is not None:
        print(check_one(args.replay.read_bytes()))
        return 0
    try:
        counts = run(args.seconds, args.seed, args.crash_dir)
    except Exception:
        traceback.print_exc()
        return 1
    total = sum(counts.values())
    print(f"{total} inputs in {args.seconds:g} s, no failure: "
          + ", ".join(f"{count} {kind}" for kind, count in counts.items()))
    return 0




if __name__ == "__main__":
    sys.exit(main())
