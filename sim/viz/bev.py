"""A static bird's-eye view (matplotlib PNG) of chosen frames, side by side, for reports.

Per panel, world frame, centred on the ego: occluders filled; truth boxes (evaluable solid
black, not evaluable dashed grey); detections filled by origin (true, ghost, clutter,
duplicate); tracks by id colour, confirmed solid, coasting dashed, unconfirmed dotted and thin,
with their recent trail and, for confirmed tracks, the 2σ ellipse of P; the ego with its range
circle and field-of-view wedge. All panels share one scale so they can be compared.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from robmot.projection import to_world
from sim.base.frames import ORIGINS
from sim.viz import style

PANEL_INCHES = 5.0     # width of one panel; the figure is n panels wide
DPI = 100
TRAIL_FRAMES = 20


def bev_png(path, frame_indices, truth, sensor, tracks, occluders=(), sensor_range: float = 80.0,
            fov_deg: float = 360.0, *, title: str | None = None, dpi: int = DPI) -> Path:
    """Write the PNG of `frame_indices` (indices into the frame lists); returns its path."""
    import matplotlib  # optional: matplotlib (the testbed extra)
    matplotlib.use("Agg", force=False)   # headless; keeps an interactive backend if one is set
    import matplotlib.pyplot as plt  # optional: matplotlib (the testbed extra)

    frames = list(frame_indices)
    if not frames:
        raise ValueError("bev_png: no frames chosen")
    bad = [i for i in frames if not 0 <= i < len(truth)]
    if bad:
        raise ValueError(f"bev_png: frames {bad} out of range [0, {len(truth) - 1}]")
    half = _half_extent(frames, truth, tracks, sensor_range)
    n = len(frames)
    fig, axes = plt.subplots(1, n, figsize=(PANEL_INCHES * n, PANEL_INCHES + 0.9), squeeze=False)
    for ax, i in zip(axes[0], frames, strict=False):
        _panel(ax, i, truth, sensor, tracks, occluders, sensor_range, fov_deg, half)
    fig.legend(handles=_legend_handles(), loc="lower center", ncol=6, fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.subplots_adjust(left=0.06 / n, right=1 - 0.02 / n, bottom=0.14, top=0.88, wspace=0.12)
    from sim.io.files import atomic_path  # start-up: loads sim.io.files

    path = Path(path)
    with atomic_path(path) as tmp:     # the old picture stays whole until the new one is
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return path


def _half_extent(frames, truth, tracks, sensor_range) -> float:
    """Half width of every panel: the vehicles and confirmed tracks within range, plus a margin
    (clutter and short-lived tracks far out would otherwise shrink the scene to specks)."""
    reach = 15.0
    for i in frames:
        ego = truth[i].ego_pose[:2, 3]
        pts = [truth[i].xyz[:, :2], tracks[i].xyz[tracks[i].confirmed, :2]]
        d = np.abs(np.vstack(pts) - ego).max(axis=1) if sum(len(p) for p in pts) else np.zeros(0)
        d = d[d <= sensor_range]
        if d.size:
            reach = max(reach, float(d.max()) + 6.0)
    return min(reach, sensor_range + 5.0)


def _panel(ax, i, truth, sensor, tracks, occluders, sensor_range, fov_deg, half) -> None:
    # optional: matplotlib (the testbed extra)
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.patches import Polygon

    tf, sf, tr = truth[i], sensor[i], tracks[i]
    pose = tf.ego_pose
    ego = pose[:2, 3]
    # sensor coverage: FOV wedge and range circle, rotated with the ego
    circle, wedge = style.fov_outline(sensor_range, fov_deg)
    c, s = np.cos(style.pose_yaw(pose)), np.sin(style.pose_yaw(pose))
    rot = np.array([[c, -s], [s, c]])
    if len(wedge):
        ax.add_patch(Polygon(wedge @ rot.T + ego, closed=True, fc=(0.26, 0.52, 0.96, 0.07),
                             ec=(0.26, 0.52, 0.96, 0.6), lw=0.8))
    ax.plot(*(circle @ rot.T + ego).T, color=(0.26, 0.52, 0.96, 0.6), lw=0.8, ls="--")
    for poly in occluders:
        ax.add_patch(Polygon(np.asarray(poly)[:, :2], closed=True, fc=(0.55, 0.43, 0.31, 0.55),
                             ec=(0.35, 0.27, 0.2), lw=0.8, zorder=1))
    # truth
    ev = (
        np.asarray(sf.evaluable, dtype=bool)
        if len(sf.evaluable) == len(tf)
        else np.ones(len(tf), bool)
    )
    corners = style.bev_corners(tf.xyz[:, :2], tf.lwh[:, :2], tf.yaw)
    ax.add_collection(PolyCollection(corners[ev], facecolors="none", edgecolors="black",
                                     linewidths=1.2, zorder=3))
    ax.add_collection(PolyCollection(corners[~ev], facecolors="none", edgecolors="0.55",
                                     linewidths=1.0, linestyles="--", zorder=3))
    # detections, LiDAR -> world
    d = sf.detections
    if len(d):
        xyz, yaw = to_world(d.xyz, d.yaw, pose)
        rgba = style.ORIGIN_RGBA[np.asarray(sf.origin, dtype=np.int64)] / 255.0
        fc = rgba.copy()
        fc[:, 3] = 0.45
        ax.add_collection(PolyCollection(style.bev_corners(xyz[:, :2], d.lwh[:, :2], yaw),
                                         facecolors=fc, edgecolors=rgba, linewidths=0.6, zorder=2))
    # tracks: trails, ellipses, boxes
    colors = style.track_rgba(tr.ids) / 255.0
    trails = _trails(tracks, i)
    if trails:
        ax.add_collection(
            LineCollection(
                [trails[t] for t in tr.ids if t in trails],
                colors=[colors[k] for k, t in enumerate(tr.ids) if t in trails],
                linewidths=1.0,
                alpha=0.7,
                zorder=4,
            )
        )
    conf = tr.confirmed
    if conf.any():
        ell = style.ellipses(
            tr.xyz[conf, :2], tr.P_diag[conf, 0], tr.P_diag[conf, 1], tr.xyz[conf, 2]
        )
        ax.add_collection(LineCollection(ell[:, :, :2], colors=colors[conf], linewidths=0.7,
                                         alpha=0.8, zorder=4))
    tc = style.bev_corners(tr.xyz[:, :2], tr.lwh[:, :2], tr.yaw)
    for mask, ls, lw in ((conf & tr.matched, "-", 2.0), (conf & ~tr.matched, "--", 2.0),
                         (~conf, ":", 0.9)):
        if mask.any():
            ax.add_collection(PolyCollection(tc[mask], facecolors="none", edgecolors=colors[mask],
                                             linewidths=lw, linestyles=ls, zorder=5))
    for k in np.flatnonzero(conf):
        x, y = tr.xyz[k, :2]
        if abs(x - ego[0]) < half and abs(y - ego[1]) < half:
            ax.annotate(str(tr.ids[k]), (x, y), xytext=(4, 4), textcoords="offset points",
                        fontsize=7, color=colors[k], zorder=6)
    # ego
    ln, w, _ = style.EGO_LWH
    ego_box = style.bev_corners(ego[None], np.array([[ln, w]]),
                                np.array([style.pose_yaw(pose)]))[0]
    ax.add_patch(Polygon(ego_box, closed=True, fc=style.EGO_RGBA / 255.0, ec="navy", zorder=6))
    ax.set_xlim(ego[0] - half, ego[0] + half)
    ax.set_ylim(ego[1] - half, ego[1] + half)
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x [m]", fontsize=8)
    n_hidden = int((~ev).sum())
    ax.set_title(
        f"frame {tf.frame}   t = {tf.t:.1f} s\n{int(ev.sum())} visible, {n_hidden} hidden, "
        f"{int(conf.sum())} confirmed ({int((conf & ~tr.matched).sum())} coasting)",
        fontsize=8,
    )


def _trails(tracks, i: int) -> dict:
    """Track id -> (n,2) positions over the last TRAIL_FRAMES frames up to frame i."""
    ids_now = set(tracks[i].ids.tolist())
    pts: dict[int, list] = {t: [] for t in ids_now}
    for tr in tracks[max(0, i - TRAIL_FRAMES + 1):i + 1]:
        for k, t in enumerate(tr.ids.tolist()):
            if t in pts:
                pts[t].append(tr.xyz[k, :2])
    return {t: np.array(p) for t, p in pts.items() if len(p) >= 2}


def _legend_handles():
    # optional: matplotlib (the testbed extra)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    h = [Line2D([], [], color="black", lw=1.2, label="truth"),
         Line2D([], [], color="0.55", lw=1.0, ls="--", label="truth, hidden / not evaluable")]
    h += [Patch(fc=np.r_[style.ORIGIN_RGBA[k, :3] / 255.0, 0.45], ec=style.ORIGIN_RGBA[k] / 255.0,
                label=f"detection: {name}") for k, name in enumerate(ORIGINS)]
    h += [Line2D([], [], color="tab:purple", lw=2.0, label="track confirmed"),
          Line2D([], [], color="tab:purple", lw=2.0, ls="--", label="track coasting"),
          Line2D([], [], color="tab:purple", lw=0.9, ls=":", label="track unconfirmed"),
          Line2D([], [], color="tab:purple", lw=0.7, label="2σ of P (confirmed), trail"),
          Patch(fc=(0.55, 0.43, 0.31, 0.55), ec=(0.35, 0.27, 0.2), label="occluder"),
          Patch(fc=style.EGO_RGBA / 255.0, ec="navy", label="ego, range, FOV")]
    return h
