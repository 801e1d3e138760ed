"""The compiled kernels of the fitted detector (sim/sensor/detector.py): the per-object work of
a frame in one call instead of a numpy call per table cell, channel or step.

They give the numbers the numpy code they replace gave, bit for bit (tests/sim/sensor/
test_sensor_kernels.py compares them with that code, kept there as the reference):
- only the operations numpy did element by element are done here (+, −, ×, /, sqrt, pow,
  comparisons; numba's `np.interp` is numpy's algorithm), in numpy's order, with no fast-math
  (no fused multiply-add);
- scipy's functions (ndtr, ndtri) stay outside, vectorised over the frame (scipy cannot be
  called from numba); a kernel that draws takes the stage's Generator as `generator_words(rng)`
  (its bit generator's addresses, a few µs a call, where passing the Generator itself costs
  numba ~25 µs to unbox) and draws from it with numba's Generator methods, which give numpy's
  numbers and leave the state where numpy leaves it, in numpy's order;
- a bin index is numpy's `searchsorted(edges, x, side="right") − 1` clamped to the bins
  (`_bin`: NaN sorts last, as in numpy).

sim/warmup.py compiles them (it runs a short scenario with a fitted profile); numba caches them
in __pycache__.
"""
from __future__ import annotations

import ctypes

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

_GENERATOR = types.NumPyRandomGeneratorType("NumPyRandomGeneratorType")
_BIT_GENERATOR = types.NumPyRandomBitGeneratorType("bit_generator")


def generator_words(rng: np.random.Generator) -> np.ndarray:
    """The addresses numba's Generator is made of (numba.core.boxing's unboxing reads the same
    ones from rng.bit_generator.ctypes): state address, state, next_uint64, next_uint32,
    next_double, bit generator. Valid while rng lives: keep rng referenced beside them."""
    c = rng.bit_generator.ctypes

    def fn(f):
        return ctypes.cast(f, ctypes.c_void_p).value

    return np.array([c.state_address, c.state.value, fn(c.next_uint64), fn(c.next_uint32),
                     fn(c.next_double), c.bit_generator.value], np.uintp)


@intrinsic
def as_generator(typingctx, words):
    """numba's Generator over the bit generator of `generator_words` (no Python object behind
    it: nothing to unbox, nothing to reference-count)."""

    def codegen(context, builder, sig, args):
        arr = context.make_array(sig.args[0])(context, builder, args[0])

        def word(i):
            return builder.load(cgutils.gep_inbounds(builder, arr.data, i))

        bg = cgutils.create_struct_proxy(_BIT_GENERATOR)(context, builder)
        bg.state_address, bg.state = word(0), word(1)
        bg.fnptr_next_uint64, bg.fnptr_next_uint32 = word(2), word(3)
        bg.fnptr_next_double, bg.bit_generator = word(4), word(5)
        g = cgutils.create_struct_proxy(_GENERATOR)(context, builder)
        g.bit_generator = bg._getvalue()
        return g._getvalue()

    return _GENERATOR(words), codegen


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
def _lt(a, b):
    """numpy's sort order: a < b, NaN after every number (NaNs equal among themselves)."""
    return a < b or (b != b and a == a)


@njit(cache=True)
def _stable_order(keys):
    """np.argsort(keys, kind='stable') of int64 or float64 keys: a bottom-up merge sort (equal
    keys keep their order; NaN last, as numpy sorts it)."""
    n = keys.size
    order = np.arange(n)
    tmp = np.empty(n, np.int64)
    width = 1
    while width < n:
        lo = 0
        while lo < n:
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            i, j, k = lo, mid, lo
            while i < mid and j < hi:
                if _lt(keys[order[j]], keys[order[i]]):
                    tmp[k] = order[j]
                    j += 1
                else:
                    tmp[k] = order[i]
                    i += 1
                k += 1
            while i < mid:
                tmp[k] = order[i]
                i += 1
                k += 1
            while j < hi:
                tmp[k] = order[j]
                j += 1
                k += 1
            lo = hi
        order, tmp = tmp, order
        width *= 2
    return order

@njit(cache=True)
def latents_step(ids_old, state_old, last_old, ids, frame, eps, w, rho):
    """One step of sim.sensor.detector.Latents: the per-object AR(1) pairs of `ids` at
    `frame` from innovations eps (n, 2, K) (already correlated), the kept state (ids_old
    sorted, state_old (m, 2, K), last_old) moved on. Returns (latents (n, K), ids, state,
    last), the new state sorted by id, stably (as numpy's argsort kind='stable'). Written as
    plain loops (no fancy indexing, no np.argsort): numba compiles it in ~3 s of CPU, not ~8."""
    n, k = ids.size, eps.shape[2]
    m = ids_old.size
    new = np.empty_like(eps)
    for a in range(n):
        for s in range(2):
            for c in range(k):
                new[a, s, c] = eps[a, s, c]
    keep = np.ones(m, np.bool_)
    if m and n:
        for a in range(n):
            i = np.searchsorted(ids_old, ids[a])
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
            for s in range(2):
                for c in range(k):
                    all_state[q, s, c] = state_old[i, s, c]
            all_last[q] = last_old[i]
            q += 1
    for a in range(n):
        all_ids[q] = ids[a]
        for s in range(2):
            for c in range(k):
                all_state[q, s, c] = new[a, s, c]
        all_last[q] = frame
        q += 1
    order = _stable_order(all_ids)
    out = np.empty((n, k))
    for a in range(n):
        for c in range(k):
            out[a, c] = np.sqrt(w[c]) * new[a, 0, c] + np.sqrt(1.0 - w[c]) * new[a, 1, c]
    ids_s = np.empty(tot, np.int64)
    state_s = np.empty((tot, 2, k))
    last_s = np.empty(tot, np.int64)
    for q in range(tot):
        o = order[q]
        ids_s[q] = all_ids[o]
        last_s[q] = all_last[o]
        for s in range(2):
            for c in range(k):
                state_s[q, s, c] = all_state[o, s, c]
    return out, ids_s, state_s, last_s


# ------------------------------------------------------------------------------- ghosts
# numpy's float64 elementwise functions these kernels use (cos, sin, hypot, arctan2, log1p,
# remainder, pow) are the C library's on x86 without AVX-512 (numpy's SVML loops are built for
# AVX512_SKX only), as numba's are: the same numbers. tests/sim/sensor/test_sensor_kernels.py
# checks it on the machine it runs on.
@njit(cache=True)
def _maximum(a, b):
    """np.maximum of two floats (NaN propagates)."""
    return a if (a >= b or a != a) else b


@njit(cache=True)
def _minimum(a, b):
    """np.minimum of two floats (NaN propagates)."""
    return a if (a <= b or a != a) else b


@njit(cache=True)
def _remainder(a, b):
    """np.remainder of two floats (numpy's npy_divmod: the sign of b)."""
    mod = np.fmod(a, b)
    if b == 0:
        return mod
    if mod != 0:
        if (b < 0) != (mod < 0):
            mod += b
    else:
        mod = np.copysign(0.0, b)
    return mod


@njit(cache=True)
def wrap(a):
    """sim.base.geometry.wrap_angle of one float: (-pi, pi]."""
    w = _remainder(a + np.pi, 2 * np.pi) - np.pi
    return np.pi if w == -np.pi else w


@njit(cache=True)
def _count_le(arr, off, size, x):
    """np.searchsorted(arr[off:off + size], x, side='right') (NaN: size)."""
    if x != x:
        return size
    k = 0
    while k < size and arr[off + k] <= x:
        k += 1
    return k


@njit(cache=True)
def class_places(u, cls, rows, rc, r_off, n_range, redges, range_p, bc, b_off,
                 n_bearing, bearing_p, th0, fov, xy):
    """xy[rows[q]] = the sensor-frame place of uniforms (u[q, 0], u[q, 1]) under the Place of
    class cls[rows[q]] (sim.sensor.detector._range_bearing: range bin and position in it,
    bearing bin and position in it over the field of view th0 + share·fov); the classes'
    histograms concatenated as sim.sensor.detector._ClassPlaces holds them."""
    for q in range(rows.size):
        a = rows[q]
        c = cls[a]
        nr = n_range[c]
        ro = r_off[c]
        x = u[q, 0] * rc[ro + nr]
        rb = _count_le(rc, ro, nr + 1, x)
        rb = min(max(rb - 1, 0), nr - 1) + ro
        frac = (x - rc[rb]) / _maximum(range_p[rb], 1e-12)
        lo = redges[rb]
        r = lo + _minimum(_maximum(frac, 0.0), 1.0) * (redges[rb + 1] - lo)
        nb = n_bearing[c]
        bo = b_off[c]
        y = u[q, 1] * bc[bo + nb]
        bi = _count_le(bc, bo, nb + 1, y)
        bi = min(max(bi - 1, 0), nb - 1)
        bfrac = (y - bc[bi + bo]) / _maximum(bearing_p[bi + bo], 1e-12)
        share = (bi + _minimum(_maximum(bfrac, 0.0), 1.0)) / nb
        th = th0 + share * fov
        xy[a, 0] = r * np.cos(th)
        xy[a, 1] = r * np.sin(th)


@njit(cache=True)
def outside_by_class(xy, rows, cls, n_cls, crop_x, crop_y):
    """(rows of `rows` whose place lies beyond the crop, grouped by class in class order and
    in row order within one; their count per class)."""
    count = np.zeros(n_cls, np.int64)
    for q in range(rows.size):
        a = rows[q]
        if not (abs(xy[a, 0]) <= crop_x and abs(xy[a, 1]) <= crop_y):
            count[cls[a]] += 1
    start = np.zeros(n_cls + 1, np.int64)
    for c in range(n_cls):
        start[c + 1] = start[c] + count[c]
    fill = start[:-1].copy()
    out = np.empty(start[n_cls], np.int64)
    for q in range(rows.size):
        a = rows[q]
        if not (abs(xy[a, 0]) <= crop_x and abs(xy[a, 1]) <= crop_y):
            out[fill[cls[a]]] = a
            fill[cls[a]] += 1
    return out, count


@njit(cache=True)
def ghost_birth_draws(words, n, share, rc, r_off, n_range, redges, range_p, bc, b_off,
                      n_bearing, bearing_p, th0, fov, crop_x, crop_y):
    """The draws of n ghost births from the ghost stage's generator (`generator_words`), as
    sim.sensor.detector.FittedGhosts drew them in numpy: uniforms u (n, 12), each birth's
    class from the shares' cumulative sums at u[:, 9], its sensor-frame place (class_places),
    and the places beyond the crop drawn again, class by class in class order, up to 20 times.
    Returns (u, cls, xy (n, 2), u[:, 2:6] clipped to [1e-12, 1 − 1e-12] and u[:, 6:8] to
    [1e-9, 1 − 1e-9] (n, 6): the levels of Φ⁻¹ for size, height and the score level's parts)."""
    rng = as_generator(words)
    u = rng.random((n, 12))
    ns = share.size
    cls = np.empty(n, np.int64)
    for a in range(n):
        cls[a] = min(_count_le(share, 0, ns, u[a, 9] * share[ns - 1]), ns - 1)
    xy = np.empty((n, 2))
    n_cls = r_off.size
    rows = np.arange(n)
    class_places(u, cls, rows, rc, r_off, n_range, redges, range_p, bc, b_off, n_bearing,
                 bearing_p, th0, fov, xy)
    out, count = outside_by_class(xy, rows, cls, n_cls, crop_x, crop_y)
    start = 0
    for c in range(n_cls):
        rows = out[start:start + count[c]].copy()
        start += count[c]
        for _ in range(20):
            if rows.size == 0:
                break
            class_places(rng.random((rows.size, 2)), cls, rows, rc, r_off, n_range, redges,
                         range_p, bc, b_off, n_bearing, bearing_p, th0, fov, xy)
            rows = outside_by_class(xy, rows, cls, n_cls, crop_x, crop_y)[0]
    q = np.empty((n, 6))
    for a in range(n):
        for j in range(6):
            lo = 1e-12 if j < 4 else 1e-9
            q[a, j] = _minimum(_maximum(u[a, 2 + j], lo), 1 - lo)
    return u, cls, xy, q


@njit(cache=True)
def ghost_lengths(u0, u1, cls, cum, c_off, c_size, tail_extra, tail_logq):
    """Run lengths [frames] from the classes' length histograms (cumulative, concatenated):
    2 + the bin of u0, the tail bin (the last) plus a geometric floor(log1p(−u1) / log1p(−q))
    where the class's tail_extra > 0 (tail_logq its log1p(−q))."""
    n = u0.size
    out = np.zeros(n, np.int64)
    for a in range(n):
        c = cls[a]
        o, m = c_off[c], c_size[c]
        k = min(_count_le(cum, o, m, u0[a] * cum[o + m - 1]), m - 1)
        ln = 2 + k
        if k == m - 1 and tail_extra[c] > 0:
            ln += np.int64(np.floor(np.log1p(-u1[a]) / tail_logq[c]))
        out[a] = ln
    return out


@njit(cache=True)
def ghost_births(xy_s, xy, g, cls, u8, length, slow, fast, truth_xy, min_gap2,
                 range_max, r_min, crop_x, crop_y, size_mean, size_sd, z_mean, z_sd, z0,
                 speed_max, sw, sf):
    """The state rows (15 columns, sim.sensor.detector.FittedGhosts) of the births kept: in
    range and crop (their sensor-frame places xy_s), min_gap from every truth vehicle (their
    world places xy)."""
    n = xy_s.shape[0]
    keep = np.zeros(n, np.bool_)
    n_keep = 0
    for a in range(n):
        rr = np.hypot(xy_s[a, 0], xy_s[a, 1])
        ok = rr <= range_max and rr >= r_min and abs(xy_s[a, 0]) <= crop_x and \
            abs(xy_s[a, 1]) <= crop_y
        if ok and truth_xy.shape[0]:
            best = np.inf
            for t in range(truth_xy.shape[0]):
                dx = xy[a, 0] - truth_xy[t, 0]
                dy = xy[a, 1] - truth_xy[t, 1]
                d2 = dx * dx + dy * dy
                if d2 < best or d2 != d2:
                    best = d2
                    if d2 != d2:
                        break
            ok = best >= min_gap2
        keep[a] = ok
        n_keep += ok
    out = np.empty((n_keep, 15))
    q = 0
    two_pi = 2 * np.pi
    for a in range(n):
        if not keep[a]:
            continue
        c = cls[a]
        speed = speed_max * u8[a]
        head = two_pi * _remainder(u8[a] * 7919.0, 1.0)
        out[q, 0] = xy[a, 0]
        out[q, 1] = xy[a, 1]
        out[q, 2] = z0 + (z_mean[c] + z_sd[c] * g[a, 3])
        out[q, 3] = speed * np.cos(head)
        out[q, 4] = speed * np.sin(head)
        for j in range(3):
            out[q, 5 + j] = _maximum(size_mean[c, j] + size_sd[c, j] * g[a, j], 0.3)
        out[q, 8] = head
        out[q, 9] = sw * slow[a] + sf * fast[a]
        out[q, 10] = length[a]
        out[q, 11] = 0.0
        out[q, 12] = c
        out[q, 13] = slow[a]
        out[q, 14] = fast[a]
        q += 1
    return out


@njit(cache=True)
def ghost_age(state, ids, dt):
    """The runs with frames left, moved on by dt [s] at their velocity."""
    m = 0
    for a in range(state.shape[0]):
        if state[a, 10] > 0:
            m += 1
    s = np.empty((m, state.shape[1]))
    out_ids = np.empty(m, np.int64)
    q = 0
    for a in range(state.shape[0]):
        if state[a, 10] > 0:
            s[q] = state[a]
            s[q, 0] += dt * state[a, 3]
            s[q, 1] += dt * state[a, 4]
            out_ids[q] = ids[a]
            q += 1
    return s, out_ids


@njit(cache=True)
def ghost_show(s, n_old, u, g, rho_slow, c_slow, rho_fast, c_fast, sw, sf, appear, max_gap):
    """A frame of the runs s (in place): the score level's AR(1) parts move on (the runs born
    before this frame), which runs show a box (first, last, appear probability, at most
    max_gap missing), misses and frames left. Returns `shown`."""
    m = s.shape[0]
    shown = np.empty(m, np.bool_)
    for a in range(m):
        if a < n_old:
            s[a, 13] = rho_slow * s[a, 13] + c_slow * g[a, 0]
            s[a, 14] = rho_fast * s[a, 14] + c_fast * g[a, 3]
            s[a, 9] = sw * s[a, 13] + sf * s[a, 14]
        sh = a >= n_old or s[a, 10] <= 1 or u[a] < appear[np.int64(s[a, 12])] or \
            s[a, 11] >= max_gap
        shown[a] = sh
        s[a, 11] = 0.0 if sh else s[a, 11] + 1
        s[a, 10] -= 1
    return shown


@njit(cache=True)
def ghost_step(words, state, ids, new, next_id, n_old, rho_slow, c_slow, rho_fast, c_fast, sw,
               sf, appear, max_gap):
    """The runs `state` (ids) with the births `new` appended (ids from next_id on), then, when
    there is a run, this frame's uniforms (m,) and normals (m, 4) from the ghost stage's
    generator (`generator_words`) and `ghost_show`. Returns (state, ids, shown, normals)."""
    n0, nn = state.shape[0], new.shape[0]
    m = n0 + nn
    s = np.empty((m, 15))
    out_ids = np.empty(m, np.int64)
    for a in range(n0):
        s[a] = state[a]
        out_ids[a] = ids[a]
    for a in range(nn):
        s[n0 + a] = new[a]
        out_ids[n0 + a] = next_id + a
    if m == 0:
        return s, out_ids, np.empty(0, np.bool_), np.empty((0, 4))
    rng = as_generator(words)
    u = rng.random(m)
    g = rng.standard_normal((m, 4))
    shown = ghost_show(s, n_old, u, g, rho_slow, c_slow, rho_fast, c_fast, sw, sf, appear,
                       max_gap)
    return s, out_ids, shown, g


@njit(cache=True)
def ghost_boxes(loc, s, shown, g, range_max, centre, half, ax, bx, ay, by, sigma_scale,
                range_k, yaw0):
    """(boxes (k, 8), their rows, the rows' classes) of the shown runs in range and view:
    sensor-frame place loc plus position noise σ(r)·g (sim.sensor.detector.xy_sigma), the
    run's size, yaw in the sensor frame; the score column is left to `ghost_scores`."""
    m = loc.shape[0]
    sel = np.empty(m, np.int64)
    k = 0
    for a in range(m):
        r = np.hypot(loc[a, 0], loc[a, 1])
        off = wrap(np.arctan2(loc[a, 1], loc[a, 0]) - centre)
        if shown[a] and r <= range_max and abs(off) <= half:
            sel[k] = a
            k += 1
    f = np.empty((k, 8))
    cls = np.empty(k, np.int64)
    for q in range(k):
        a = sel[q]
        r = np.hypot(loc[a, 0], loc[a, 1])
        grow = sigma_scale * (1.0 + range_k * r)
        f[q, 0] = loc[a, 0] + (np.sqrt(ax + bx * r * r) * grow) * g[a, 1]
        f[q, 1] = loc[a, 1] + (np.sqrt(ay + by * r * r) * grow) * g[a, 2]
        f[q, 2] = loc[a, 2]
        f[q, 3] = s[a, 5]
        f[q, 4] = s[a, 6]
        f[q, 5] = s[a, 7]
        f[q, 6] = wrap(s[a, 8] - yaw0)
        cls[q] = np.int64(s[a, 12])
    return f, sel[:k].copy(), cls


# ------------------------------------------------------------------------------- jitter
@njit(cache=True)
def jitter_apply(f, err, e, flip, scale, r, ax, bx, ay, by, sigma_scale, range_k, sigma_z,
                 size_sigma_rel, yaw_sigma):
    """The boxes f (n, 8) with the fitted errors err (n, 7: x, y standardised, z [m], l, w, h
    relative, yaw [rad]) applied times `scale` (y and yaw away from the x axis), x and y times
    σ(r) (sim.sensor.detector.xy_sigma), the heading flipped where `flip`; a knob that is set
    (>= 0; < 0: not set) replaces its channel by that σ times the latent e."""
    n = f.shape[0]
    out = f.copy()
    for a in range(n):
        side = 1.0 if f[a, 1] >= 0 else -1.0
        s = scale[a]
        grow = sigma_scale * (1.0 + range_k * r[a])
        sx = np.sqrt(ax + bx * r[a] * r[a]) * grow
        sy = np.sqrt(ay + by * r[a] * r[a]) * grow
        out[a, 0] += sx * (err[a, 0] * s)
        out[a, 1] += sy * ((err[a, 1] * s) * side)
        out[a, 2] += err[a, 2] * s if sigma_z < 0 else sigma_z * e[a, 2]
        for j in range(3):
            rel = err[a, 3 + j] * s if size_sigma_rel < 0 else size_sigma_rel * e[a, 3 + j]
            out[a, 3 + j] = _maximum(f[a, 3 + j] * (1.0 + rel), 0.1)
        dyaw = (err[a, 6] * s) * side if yaw_sigma < 0 else yaw_sigma * e[a, 6]
        out[a, 6] = wrap((f[a, 6] + dyaw) + (np.pi if flip[a] else 0.0))
    return out


# ------------------------------------------------------------------- detection, duplicates
@njit(cache=True)
def detection_table(p_tab, p_hidden, det_range, det_visible, r, vis, in_fov, range_max,
                    detect_hidden, x, crop_x, crop_scale):
    """(P(detected | range bin, visible bin) — the hidden column where v = 0 for a hidden box
    the sensor detects, else 0 — and the crop's logistic argument (crop_x − |x|) / crop_scale)
    of truth boxes: sim.sensor.detector.detection_probability before its expit."""
    n = r.size
    p = np.empty(n)
    arg = np.empty(n)
    for a in range(n):
        ri = _bin(det_range, r[a])
        if vis[a] > 0:
            p[a] = p_tab[ri, _bin(det_visible, vis[a])]
        elif vis[a] <= 0 and in_fov[a] > 0 and r[a] <= range_max and detect_hidden:
            p[a] = p_hidden[ri]
        else:
            p[a] = 0.0
        arg[a] = (crop_x - abs(x[a])) / crop_scale
    return p, arg


@njit(cache=True)
def detection_finish(p, crop, y, crop_y, kinds, kind):
    """p · σ(crop) · [|y| <= crop_y] · the kind's factor."""
    out = np.empty(p.size)
    for a in range(p.size):
        inside = 1.0 if abs(y[a]) <= crop_y else 0.0
        out[a] = p[a] * crop[a] * inside * kinds[kind[a]]
    return out


@njit(cache=True)
def duplicates_apply(f, i, u, g, prob, off, scores, levels, origin):
    """The second boxes of the detections (f, i) whose u[:, 0] < prob: moved by off · g[:, :2]
    in x, y, turned by 0.1 · g[:, 2], scored from `scores` at u[:, 1], of `origin`."""
    m = f.shape[0]
    k = 0
    for a in range(m):
        if u[a, 0] < prob:
            k += 1
    fo = np.empty((k, 8))
    io = np.empty((k, 3), np.int64)
    q = 0
    for a in range(m):
        if u[a, 0] < prob:
            fo[q] = f[a]
            io[q] = i[a]
            fo[q, 0] += off * g[a, 0]
            fo[q, 1] += off * g[a, 1]
            fo[q, 6] = wrap(f[a, 6] + 0.1 * g[a, 2])
            fo[q, 7] = np.interp(u[a, 1], levels, scores)
            io[q, 1] = origin
            q += 1
    return fo, io


# ------------------------------------------------------------------- a frame's true boxes
@njit(cache=True)
def _expit(x):
    """scipy.special.expit of one float: 1 / (1 + exp(−x)) (its formula, the same numbers:
    tests/sim/sensor/test_sensor_kernels.py checks it)."""
    return 1.0 / (1.0 + np.exp(-x))


@njit(cache=True)
def true_frame_draws(w_det, w_score, w_jitter, w_vol, volatile, ids, frame, p_tab, p_hidden,
                     det_range, det_visible, r, vis, in_fov, range_max, detect_hidden, x, y,
                     crop_x, crop_scale, crop_y, kinds, kind, keep, det_ids, det_state,
                     det_last, det_w, det_rho, sc_ids, sc_state, sc_last, sc_w, sc_rho,
                     coupling):
    """The first part of a frame of sim.sensor.detector.FittedDetector: P(detected) of the
    truth boxes (detection_table, expit, detection_finish, times `keep` = 1 − miss_rate), the
    frame's draws of the detect, score, jitter (normals (n, 14), then uniforms (n,)) and, when
    `volatile`, volatility stages from their generators (`generator_words`), the detection
    latent's step, the score latent's innovations coupled to it (when coupling != 0) and its
    step. Returns (p, w, z, jitter normals, jitter uniforms, volatility normals, the detection
    latent's new (ids, state, last), the score latent's)."""
    n = ids.size
    p0, arg = detection_table(p_tab, p_hidden, det_range, det_visible, r, vis, in_fov,
                              range_max, detect_hidden, x, crop_x, crop_scale)
    crop = np.empty(n)
    for a in range(n):
        crop[a] = _expit(arg[a])
    p = detection_finish(p0, crop, y, crop_y, kinds, kind)
    for a in range(n):
        p[a] = p[a] * keep
    eps_w = as_generator(w_det).standard_normal((n, 2))
    eps_z = as_generator(w_score).standard_normal((n, 2))
    jr = as_generator(w_jitter)
    eps_j = jr.standard_normal((n, 14))
    u_j = jr.random(n)
    eps_v = as_generator(w_vol).standard_normal((n, 2)) if volatile else np.empty((0, 2))
    if coupling != 0:
        sq = np.sqrt(1.0 - coupling * coupling)
        for a in range(n):
            for j in range(2):
                eps_z[a, j] = (-coupling) * eps_w[a, j] + sq * eps_z[a, j]
    w, d_ids, d_state, d_last = latents_step(det_ids, det_state, det_last, ids, frame,
                                             eps_w.reshape((n, 2, 1)), det_w, det_rho)
    z, s_ids, s_state, s_last = latents_step(sc_ids, sc_state, sc_last, ids, frame,
                                             eps_z.reshape((n, 2, 1)), sc_w, sc_rho)
    return (p, w[:, 0].copy(), z[:, 0].copy(), eps_j, u_j, eps_v, d_ids, d_state, d_last,
            s_ids, s_state, s_last)


@njit(cache=True)
def true_frame_boxes(xyz, lwh, yaw, r, vis, level, hit, ids, ts_q4, levels, ts_range,
                     ts_visible, loc_q, loc_level, loc_visible, u, e, u_flip, flip_prob,
                     scale_edges, scale_by_range, ax, bx, ay, by, sigma_scale, range_k,
                     sigma_z, size_sigma_rel, yaw_sigma, w_dup, dup_prob, dup_off, dup_scores,
                     origin_true, origin_dup):
    """The second part of a frame of sim.sensor.detector.FittedDetector: the truth boxes
    scored (their true-score tables at `level`), jittered (the localisation tables at the
    latents' levels u, jitter_apply; flipped where u_flip < flip_prob; the error scale of
    each box's range bin, scale_edges / scale_by_range), the detected ones (`hit`) kept as
    origin_true boxes of their truth id, then the duplicate stage's draws (uniforms (m, 2),
    normals (m, 3), `generator_words`) and `duplicates_apply`. Returns (true f, i, duplicate
    f, i)."""
    n = r.size
    f = np.empty((n, 8))
    sc = cell_quantiles(ts_q4, levels, ts_range, r, ts_visible, vis, level.reshape((n, 1)))
    scale = np.empty(n)
    flip = np.empty(n, np.bool_)
    for a in range(n):
        for j in range(3):
            f[a, j] = xyz[a, j]
            f[a, 3 + j] = lwh[a, j]
        f[a, 6] = yaw[a]
        f[a, 7] = sc[a, 0]
        scale[a] = scale_by_range[_bin(scale_edges, r[a])]
        flip[a] = u_flip[a] < flip_prob
    err = cell_quantiles(loc_q, levels, loc_level, level, loc_visible, vis, u)
    out = jitter_apply(f, err, e, flip, scale, r, ax, bx, ay, by, sigma_scale, range_k,
                       sigma_z, size_sigma_rel, yaw_sigma)
    m = 0
    for a in range(n):
        if hit[a]:
            m += 1
    tf = np.empty((m, 8))
    ti = np.empty((m, 3), np.int64)
    q = 0
    for a in range(n):
        if hit[a]:
            tf[q] = out[a]
            ti[q, 0] = ids[a]
            ti[q, 1] = origin_true
            ti[q, 2] = -1
            q += 1
    rng = as_generator(w_dup)
    ud = rng.random((m, 2))
    gd = rng.standard_normal((m, 3))
    df, di = duplicates_apply(tf, ti, ud, gd, dup_prob, dup_off, dup_scores, levels, origin_dup)
    return tf, ti, df, di


# ------------------------------------------------------------------------- the frame's join
@njit(cache=True)
def _rows_into(fp, ip, f, i, q):
    """fp, ip's rows into f, i from row q on; returns the next row."""
    for a in range(fp.shape[0]):
        for j in range(8):
            f[q, j] = fp[a, j]
        for j in range(3):
            i[q, j] = ip[a, j]
        q += 1
    return q


@njit(cache=True)
def frame_join(f0, i0, f1, i1, f2, i2, f3, i3):
    """sim.sensor.model._frame's join of four stages' boxes (f (m, 8) float64, i (m, 3)
    int64 each): all rows ordered by descending score, stably (np.argsort(−score,
    kind='stable')), as the columns a frame holds: (xyz (M, 3), lwh (M, 3), yaw, score,
    truth_id, origin (int8), ghost_id)."""
    n = f0.shape[0] + f1.shape[0] + f2.shape[0] + f3.shape[0]
    f = np.empty((n, 8))
    i = np.empty((n, 3), np.int64)
    q = _rows_into(f0, i0, f, i, 0)
    q = _rows_into(f1, i1, f, i, q)
    q = _rows_into(f2, i2, f, i, q)
    q = _rows_into(f3, i3, f, i, q)
    key = np.empty(n)
    for a in range(n):
        key[a] = -f[a, 7]
    order = _stable_order(key)
    xyz = np.empty((n, 3))
    lwh = np.empty((n, 3))
    yaw = np.empty(n)
    score = np.empty(n)
    tid = np.empty(n, np.int64)
    origin = np.empty(n, np.int8)
    gid = np.empty(n, np.int64)
    for q in range(n):
        a = order[q]
        for j in range(3):
            xyz[q, j] = f[a, j]
            lwh[q, j] = f[a, 3 + j]
        yaw[q] = f[a, 6]
        score[q] = f[a, 7]
        tid[q] = i[a, 0]
        origin[q] = np.int8(i[a, 1])
        gid[q] = i[a, 2]
    return xyz, lwh, yaw, score, tid, origin, gid
