"""Curves: unroll (placeholder while the vectorised version is written)."""
def unroll(angles, seq, *, axis=0, reference=None, degrees=False, lock_tol=1e-9):
    raise NotImplementedError
def unflip_quat(quat, *, axis=0):
    raise NotImplementedError
