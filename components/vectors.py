"""Small vector helpers shared by the components."""
from __future__ import annotations

import numpy as np


def cross(a, b) -> np.ndarray:
    """a × b over the last axis (length 3), broadcasting the others; the same numbers as
    np.cross, about 4x faster on the small arrays of a step (np.cross moves axes around)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    x = a1 * b2 - a2 * b1
    out = np.empty(x.shape + (3,))
    out[..., 0] = x
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out
