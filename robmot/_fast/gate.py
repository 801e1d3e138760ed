"""A. The observational gate (Algorithm 1) of the compiled backend; robmot/gate.py is the
numpy side."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from robmot._fast.pairs import _MARGIN, _near

if TYPE_CHECKING:
    from robmot._fast.pairs import Grid
    from robmot._typing import BoolArray, FloatArray


@njit(cache=True)
def _gate(keep: BoolArray, dscore: FloatArray, dx: FloatArray, dy: FloatArray, px: FloatArray,
          py: FloatArray, conf: BoolArray, a_conf: float, a_nconf: float, sigma: float,
          grid: Grid, use_grid: bool, strict: bool) -> None:
    """Algorithm 1: drop ≤ α_conf, pass ≥ α_nconf, between: pass within σ of a confirmed
    track (squared distance, as robmot/gate.py); `strict` (the code's bounds): drop < α_conf,
    within < σ."""
    buf = np.empty(px.shape[0], np.int64)
    reach = sigma * _MARGIN
    any_conf = False
    for i in range(conf.shape[0]):
        any_conf |= conf[i]
    for j in range(dscore.shape[0]):
        s = dscore[j]
        if not (s >= a_conf if strict else s > a_conf):
            continue
        if s >= a_nconf:
            keep[j] = True
        elif any_conf:
            cnt = _near(dx[j], dy[j], px, py, reach, grid, use_grid, buf)
            for k in range(cnt):
                i = buf[k]
                if conf[i]:
                    ex, ey = dx[j] - px[i], dy[j] - py[i]
                    d2 = ex * ex + ey * ey
                    if d2 < sigma * sigma or (d2 == sigma * sigma and not strict):
                        keep[j] = True
                        break

