"""The profile's false_boxes section: false boxes linked frame to frame into runs (link_runs:
Hungarian on BEV distance from the run's predicted place, within the link gate, up to max_gap
frames missing); one-box runs are clutter, longer runs ghosts in classes of run length and score;
rates, run-length histograms, appear probability, score tables and persistence, places and
sizes. Runs that lead into a Car label track's first box (head_start_runs) can be left out: a
profile's head start draws them."""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment

from sim.fit.observations import DONTCARE, FALSE, Observations
from sim.fit.persistence import fit_persistence
from sim.fit.tables import normal_scores_in, quantile_table
from sim.sensor.fitted import STILL, FalseBoxes, GhostClass, Place
from sim.sensor.tables import cdf

PLACE_EDGES = (0.0, 5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)
BEARING_BINS = 10
GHOST_LENGTH_BINS = 20          # P(length = 2 .. 20), then the tail 21+
GHOST_LENGTH_BANDS = (2, 4, 11, 31)     # [frames] lower edges of run-length bands
GHOST_SCORE_BANDS = (0.0, 0.5, 0.9)      # bands of a run's mean-score rank in its length band


def link_runs(seq, frame, xy, gate: float, max_gap: int) -> np.ndarray:
    """Run id of each false box: linked frame to frame by Hungarian assignment on the BEV
    distance to where each run is predicted (its last box moved on by its last displacement
    per frame: without ego poses a static object drifts through the sensor frame at the ego's
    speed), within `gate` [m], runs last seen at most max_gap + 1 frames before."""
    run = np.full(seq.size, -1, np.int64)
    order = np.lexsort((frame, seq))
    nxt = 0
    s_o, f_o = seq[order], frame[order]
    bounds = np.flatnonzero(np.r_[True, (np.diff(s_o) != 0) | (np.diff(f_o) != 0), True])
    act = {"run": [], "xy": [], "vel": [], "last": []}
    act_seq = None
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        idx = order[a:b]
        sq, fr = int(s_o[a]), int(f_o[a])
        if sq != act_seq:
            act, act_seq = {"run": [], "xy": [], "vel": [], "last": []}, sq
        keep = [i for i, t in enumerate(act["last"]) if fr - t <= max_gap + 1]
        act = {k: [v[i] for i in keep] for k, v in act.items()}
        taken = np.full(idx.size, -1)
        if act["run"]:
            gap = fr - np.asarray(act["last"], float)
            pred = np.asarray(act["xy"]) + np.asarray(act["vel"]) * gap[:, None]
            dist = np.linalg.norm(pred[:, None] - xy[idx][None], axis=2)
            ri, ci = linear_sum_assignment(np.where(dist <= gate, dist, 1e6))
            ok = dist[ri, ci] <= gate
            taken[ci[ok]] = ri[ok]
        for c, i in enumerate(idx):
            if taken[c] >= 0:
                k = taken[c]
                run[i] = act["run"][k]
                act["vel"][k] = (xy[i] - act["xy"][k]) / (fr - act["last"][k])
                act["xy"][k], act["last"][k] = xy[i], fr
            else:
                run[i] = nxt
                for key, v in (("run", nxt), ("xy", xy[i]), ("vel", np.zeros(2)), ("last", fr)):
                    act[key].append(v)
                nxt += 1
    return run


def _place(idx, obs: Observations) -> Place:
    if idx.size == 0:
        return Place(PLACE_EDGES, tuple([1.0 / (len(PLACE_EDGES) - 1)] * (len(PLACE_EDGES) - 1)),
                     tuple([1.0 / BEARING_BINS] * BEARING_BINS), (4.0, 1.7, 1.5), (0.3, 0.1, 0.1),
                     -0.8, 0.3)
    r = np.hypot(obs.d_xyz[idx, 0], obs.d_xyz[idx, 1])
    top = max(PLACE_EDGES[-1], math.ceil(r.max()))
    edges = PLACE_EDGES[:-1] + (float(top),)
    h = np.histogram(np.clip(r, 0, top), bins=edges)[0].astype(float)
    b = np.histogram(obs.d_bearing_share[idx], bins=BEARING_BINS, range=(0, 1))[0].astype(float)
    return Place(range_edges_m=edges, range_p=tuple(h / h.sum()), bearing_p=tuple(b / b.sum()),
                 size_mean_m=tuple(map(float, obs.d_lwh[idx].mean(axis=0))),
                 size_sd_m=tuple(map(float, obs.d_lwh[idx].std(axis=0))),
                 z_mean_m=float(obs.d_xyz[idx, 2].mean()), z_sd_m=float(obs.d_xyz[idx, 2].std()))


def head_start_runs(obs: Observations, fb: np.ndarray, run: np.ndarray, link_gate: float,
                    max_gap: int) -> np.ndarray:
    """Per false run (ids of `run`, the runs of the false boxes `fb`): it is the head start of
    a Car label track — its last box at most max_gap + 1 frames before the first frame f0 > 0
    of the track's label, and, moved on at the run's last displacement per frame, within
    `link_gate` [m] of the label's first box. Such boxes are the real car seen before KITTI
    labels it: a replay draws them from the car itself (the profile's head_start), so they are
    no false boxes of the profile. Each label start takes its nearest candidate run."""
    n_runs = int(run.max()) + 1 if run.size else 0
    out = np.zeros(n_runs, bool)
    if not n_runs:
        return out
    car = np.flatnonzero(obs.l_kind == "Car")
    key = obs.l_seq[car].astype(np.int64) * (1 << 32) + obs.l_id[car].astype(np.int64)
    order = np.lexsort((obs.l_frame[car], key))
    k_o = key[order]
    first = car[order[np.r_[True, k_o[1:] != k_o[:-1]]]]
    first = first[obs.l_frame[first] > 0]
    # each run's last box and its last displacement per frame
    o = np.lexsort((obs.d_frame[fb], run))
    r_o, i_o = run[o], fb[o]
    end = np.flatnonzero(np.r_[r_o[1:] != r_o[:-1], True])
    last = i_o[end]
    prev_ok = (end > 0) & (np.r_[-1, r_o][end] == r_o[end])
    prev = np.where(prev_ok, i_o[np.maximum(end - 1, 0)], last)
    dt = np.maximum(obs.d_frame[last] - obs.d_frame[prev], 1)
    vel = (obs.d_xyz[last, :2] - obs.d_xyz[prev, :2]) / dt[:, None]
    rid = r_o[end]
    by_seq: dict = {}
    for j, i in enumerate(last):
        by_seq.setdefault(int(obs.d_seq[i]), []).append(j)
    for li in first:
        cand = by_seq.get(int(obs.l_seq[li]))
        if not cand:
            continue
        cand = np.asarray(cand)
        gap = obs.l_frame[li] - obs.d_frame[last[cand]]
        ok = (gap >= 1) & (gap <= max_gap + 1) & ~out[rid[cand]]
        if not ok.any():
            continue
        c = cand[ok]
        pred = obs.d_xyz[last[c], :2] + vel[c] * gap[ok][:, None]
        dist = np.linalg.norm(pred - obs.l_xy[li], axis=1)
        if dist.min() <= link_gate:
            out[rid[c[np.argmin(dist)]]] = True
    return out


def fit_false_boxes(obs: Observations, link_gate: float, max_gap: int,
                    exclude_head_start: bool = False):
    """The false_boxes section; with `exclude_head_start`, the runs `head_start_runs` finds
    are left out of every statistic (the profile's head_start draws them)."""
    fb = np.flatnonzero(obs.d_class == FALSE)
    nf = max(obs.frames, 1)
    run = link_runs(obs.d_seq[fb], obs.d_frame[fb], obs.d_xyz[fb, :2], link_gate, max_gap)
    n_head_runs = n_head_boxes = 0
    if exclude_head_start and run.size:
        head = head_start_runs(obs, fb, run, link_gate, max_gap)
        keep = ~head[run]
        n_head_runs, n_head_boxes = int(head.sum()), int((~keep).sum())
        fb, run = fb[keep], run[keep]
        run = np.unique(run, return_inverse=True)[1].astype(np.int64)
    n_runs = int(run.max()) + 1 if run.size else 0
    first = np.full(n_runs, np.iinfo(np.int64).max)
    last = np.full(n_runs, -1)
    np.minimum.at(first, run, obs.d_frame[fb])
    np.maximum.at(last, run, obs.d_frame[fb])
    count = np.bincount(run, minlength=n_runs)
    length = last - first + 1
    single = length[run] == 1
    clutter, ghost = fb[single], fb[~single]
    g_runs = np.flatnonzero(length >= 2)
    g_run = run[~single]                      # the run of each ghost box
    start_mask = obs.d_frame[ghost] == first[g_run]
    starts, start_run = ghost[start_mask], g_run[start_mask]
    g_scores = obs.d_score[ghost]
    # runs by their mean score level (rank among the ghost runs of the boxes' pooled table)
    pooled = quantile_table(g_scores)
    level = cdf(pooled, g_scores)
    run_mean = np.bincount(g_run, weights=level, minlength=n_runs) / np.maximum(count, 1)
    # classes: run-length band x band of the run's mean-score rank within its length band
    lband = np.clip(np.searchsorted(GHOST_LENGTH_BANDS, length, side="right") - 1, 0,
                    len(GHOST_LENGTH_BANDS) - 1)
    run_class = np.zeros(n_runs, np.int64)
    for b in range(len(GHOST_LENGTH_BANDS)):
        rb = g_runs[lband[g_runs] == b]
        rank = (np.argsort(np.argsort(run_mean[rb], kind="stable"), kind="stable") + 0.5) / \
            max(rb.size, 1)
        sband = np.clip(np.searchsorted(GHOST_SCORE_BANDS, rank, side="right") - 1, 0,
                        len(GHOST_SCORE_BANDS) - 1)
        run_class[rb] = b * len(GHOST_SCORE_BANDS) + sband
    classes, gz = [], np.zeros(ghost.size)
    for c in range(len(GHOST_LENGTH_BANDS) * len(GHOST_SCORE_BANDS)):
        rc = g_runs[run_class[g_runs] == c]
        boxes = ghost[run_class[g_run] == c]
        hist = np.bincount(np.minimum(length[rc], GHOST_LENGTH_BINS + 1) - 2,
                           minlength=GHOST_LENGTH_BINS).astype(float)
        tail = length[rc][length[rc] >= GHOST_LENGTH_BINS + 1]
        inner = rc[length[rc] >= 3]
        table = quantile_table(obs.d_score[boxes]) if boxes.size else pooled
        m = run_class[g_run] == c
        gz[m] = normal_scores_in(table, g_scores[m])
        classes.append(GhostClass(
            share=rc.size / max(g_runs.size, 1),
            lengths=tuple(hist / hist.sum()) if hist.sum() else
            tuple([1.0] + [0.0] * (GHOST_LENGTH_BINS - 1)),
            tail_mean=float(tail.mean()) if tail.size else float(GHOST_LENGTH_BINS + 1),
            appear_prob=float((count[inner] - 2).sum() / max((length[inner] - 2).sum(), 1))
            if inner.size else 1.0,
            scores=table,
            place=_place(starts[np.isin(start_run, rc)], obs) if rc.size >= 20
            else _place(starts, obs)))
    rho_g = fit_persistence([gz], obs.d_seq[ghost], obs.d_frame[ghost], g_run) \
        if ghost.size else STILL
    fov = sum(w * n for w, n in obs.fov_deg) / max(sum(n for _, n in obs.fov_deg), 1)
    out = FalseBoxes(
        fov_deg=float(fov), link_gate_m=link_gate, max_gap=max_gap,
        clutter_per_frame=clutter.size / nf, clutter_scores=quantile_table(obs.d_score[clutter]),
        clutter_place=_place(clutter, obs),
        ghost_births_per_frame=g_runs.size / nf, ghost_classes=tuple(classes),
        ghost_persistence=rho_g,
        dontcare_per_frame=float((obs.d_class == DONTCARE).sum() / nf))
    return out, {"runs": n_runs, "ghost_runs": int(g_runs.size), "false_boxes": int(fb.size),
                 "run_length": length, "run_count": count, "head_start_runs": n_head_runs,
                 "head_start_boxes": n_head_boxes}
