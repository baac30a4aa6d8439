"""Unroll kernels: Euler-angle curves made continuous, in the working unit, without validation.

- :mod:`.fast`: the blocked path for curves with no frame at gimbal lock, no real jump and
  no exact tie (the common case, which decides unroll's speed);
- :mod:`.general`: every curve, with exact ties, real jumps and runs of locked frames;
- :mod:`.branches`: the per-frame costs of keeping or changing branch, shared by both.

:func:`eulerfilter.unroll.unroll` validates and chooses between the two paths.
"""
