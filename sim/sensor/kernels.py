"""The compiled kernels of the fitted detector (sim/sensor/detector.py): the per-object work of
a frame in one call instead of a numpy call per table cell, channel or step.

They give the numbers the numpy code they replace gave, bit for bit (tests/sim/sensor/
test_sensor_kernels.py compares them with that code, kept there as the reference):
- only the operations numpy did element by element are done here (+, −, ×, /, sqrt, pow,
  comparisons; numba's `np.interp` is numpy's algorithm), in numpy's order, with no fast-math
  (no fused multiply-add);
- the random draws and scipy's functions (ndtr, ndtri) stay outside, vectorised over the frame:
  passing a Generator into a kernel costs ~25 µs a call, and scipy cannot be called from numba;
- a bin index is numpy's `searchsorted(edges, x, side="right") − 1` clamped to the bins
  (`_bin`: NaN sorts last, as in numpy).

sim/warmup.py compiles them (it runs a short scenario with a fitted profile); numba caches them
in __pycache__.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _bin(edges, x):
    """numpy's min(max(searchsorted(edges, x, side='right') - 1, 0), edges.size - 1) for one
    x: the bin of lower `edges` x falls in (below the first: 0; the last is open; NaN: the
    last, as numpy sorts NaN after every number)."""
    n = edges.size
    if x != x:
        return n - 1
    k = 0
    while k < n and edges[k] <= x:
        k += 1
    return min(max(k - 1, 0), n - 1)


@njit(cache=True)
def cell_quantiles(tables, levels, edges_a, a, edges_b, b, u):
    """(n, C) values: row k, channel c is the quantile table tables[i, j, c] (at `levels`) at
    level u[k, c], (i, j) the bins of a[k] in edges_a and of b[k] in edges_b. tables
    (A, B, C, L); u (n, C). The loop over a frame's (range bin, visible class) cells and
    channels of np.interp calls, row by row."""
    n, c = u.shape
    out = np.empty((n, c))
    for k in range(n):
        i = _bin(edges_a, a[k])
        j = _bin(edges_b, b[k])
        for ch in range(c):
            out[k, ch] = np.interp(u[k, ch], levels, tables[i, j, ch])
    return out


@njit(cache=True)
def class_quantiles(tables, levels, cls, u):
    """(n,) values: tables[cls[k]] (at `levels`) at level u[k]; tables (C, L)."""
    n = u.size
    out = np.empty(n)
    for k in range(n):
        out[k] = np.interp(u[k], levels, tables[cls[k]])
    return out


@njit(cache=True)
def latents_step(ids_old, state_old, last_old, ids, frame, eps, w, rho):
    """One step of sim.sensor.detector.Latents: the per-object AR(1) pairs of `ids` at
    `frame` from innovations eps (n, 2, K) (already correlated), the kept state (ids_old
    sorted, state_old (m, 2, K), last_old) moved on. Returns (latents (n, K), ids, state,
    last), the new state sorted by id (stably: as numpy's argsort kind='stable')."""
    n, k = ids.size, eps.shape[2]
    m = ids_old.size
    new = eps.copy()
    keep = np.ones(m, np.bool_)
    if m and n:
        for a in range(n):
            i = np.searchsorted(ids_old, ids[a])      # side='left', as numpy's default
            if i > m - 1:
                i = m - 1
            if ids_old[i] == ids[a]:
                g = frame - last_old[i]
                if g < 1:
                    g = 1
                gf = float(g)
                for s in range(2):
                    for c in range(k):
                        r = rho[s, c] ** gf
                        new[a, s, c] = r * state_old[i, s, c] + np.sqrt(1.0 - r * r) * eps[a, s, c]
                keep[i] = False
    n_keep = 0
    for i in range(m):
        if keep[i]:
            n_keep += 1
    tot = n_keep + n
    all_ids = np.empty(tot, np.int64)
    all_state = np.empty((tot, 2, k))
    all_last = np.empty(tot, np.int64)
    q = 0
    for i in range(m):
        if keep[i]:
            all_ids[q] = ids_old[i]
            all_state[q] = state_old[i]
            all_last[q] = last_old[i]
            q += 1
    for a in range(n):
        all_ids[q] = ids[a]
        all_state[q] = new[a]
        all_last[q] = frame
        q += 1
    order = np.argsort(all_ids, kind="mergesort")
    out = np.empty((n, k))
    for a in range(n):
        for c in range(k):
            out[a, c] = np.sqrt(w[c]) * new[a, 0, c] + np.sqrt(1.0 - w[c]) * new[a, 1, c]
    return out, all_ids[order], all_state[order], all_last[order]
