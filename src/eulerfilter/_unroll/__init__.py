"""Unroll kernels: Euler-angle curves made continuous, in the working unit, without validation.

- :mod:`.fast`: the blocked recurrence for stretches with no frame at gimbal lock (the common
  case, which decides unroll's speed), restarted at exact ties;
- :mod:`.general`: curves with locked frames or real jumps, cut at those events, the
  stretches between them through :mod:`.fast`;
- :mod:`.locked`: one run of locked frames (the look-ahead, or the closest loop);
- :mod:`.branches`: the per-frame costs of keeping or changing branch.
- :mod:`.causal`: ``unroll(causal=True)``, the step rule of :mod:`eulerfilter._step` (the
  filter's) along whole curves: the blocked recurrence between events, the step at them.

:func:`eulerfilter.unroll.unroll` validates and chooses between the fast and general paths.
The blocked recurrence's loop runs compiled where numba imports (:mod:`eulerfilter._compiled`),
for the fast path and the general path's stretches alike.
"""
