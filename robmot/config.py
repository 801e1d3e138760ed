"""Typed, frozen tracker configuration and the per-detector presets (paper appendix table).

Every field carries the paper's symbol and unit. Defaults are the paper's where the paper is
explicit; the authors' C++ choices are switches (see docs/tracker.md).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Literal

Association = Literal["hungarian", "greedy"]
ValidityScore = Literal["paper", "code"]
Output = Literal["online", "retrospective"]
ReportBox = Literal["filtered", "detection"]
CertaintyAs = Literal["variance", "std"]
HungarianCost = Literal["clipped", "max_matches"]
DtModel = Literal["constant", "range"]
Bounds = Literal["paper", "code"]


@dataclass(frozen=True)
class TrackerConfig:
    # --- A. multi-stage observational gate (Algorithm 1) ---------------------------------
    alpha_conf: float = 0.0        # α_conf: drop detections with score <= α_conf  [native score]
    alpha_nconf: float = 0.0       # α_nconf: pass detections with score >= α_nconf [native score]
    bounds: Bounds = "paper"       # which side of a threshold its value falls on.
                                   # "paper" (Algorithm 1, Section B): drop score <= α_conf;
                                   # the gate's near-a-confirmed-track test and association
                                   # accept a BEV distance <= σ ("exceeds σ" starts a track).
                                   # "code" (the authors' C++): drop score < α_conf
                                   # (util.cpp:160), near test distance < σ (util.cpp:164),
                                   # association distance < σ (ObjectAssociation.cpp:141 clips
                                   # the matrix at σ, :75 stops at distance/σ >= 1)
    # --- B. association -------------------------------------------------------------------
    sigma: float = 3.0             # σ: BEV Euclidean gate for association and the gate  [m]
    association: Association = "hungarian"   # paper: Hungarian; authors' code: greedy NN
    hungarian_cost: HungarianCost = "clipped"  # cost of a pair beyond σ in the assignment:
                                   # "clipped": σ, i.e. leaving a detection or track unmatched
                                   # costs σ (the code's matrix is clipped at σ the same way);
                                   # "max_matches": more than any feasible set (as many gated
                                   # pairs as possible, then the least total distance)
    # --- C. constant-acceleration Kalman filter on (x, y, vx, vy, ax, ay) ----------------
    dt: float = 0.1                # Δt between frames  [s] (KITTI 10 Hz)
    use_dt_noise: bool = True      # add D_t to S = H P Hᵀ + R + D_t
    dt_var_x: float = 0.034966     # D_t σ_x²  [m²]
    dt_var_y: float = 0.019720     # D_t σ_y²  [m²]
    dt_model: DtModel = "constant"  # "constant": D_t = diag(dt_var_x, dt_var_y) along the
                                   # world axes (the paper; the code's constant 2×2 D);
                                   # "range": σ²(r) = dt_var + dt_var_r2·r² along the LiDAR's
                                   # x/y axes at the detection's BEV range r, turned into the
                                   # world axes with the ego heading (the paper's future work;
                                   # docs/tracker.md, `robmot calibrate --by-range`)
    dt_var_x_r2: float = 0.0       # growth of σ_x² with r² (dt_model=range)  [m²/m²]
    dt_var_y_r2: float = 0.0       # growth of σ_y² with r² (dt_model=range)  [m²/m²]
    r_var: float = 0.0             # R: LiDAR measurement noise variance per axis [m²]
                                   # (paper has R_t; the authors' code has no R: 0)
    p0_pos: float = 2.0            # initial P diagonal, position  [m²]
    p0_vel: float = 4.0            # initial P diagonal, velocity  [m²/s²]
    p0_acc: float = 8.0            # initial P diagonal, acceleration  [m²/s⁴]
    q_v: float = 0.1               # process noise intensity (velocity block)
    q_a: float = 0.01              # process noise intensity (acceleration / jerk block)
    # --- D. trajectory validity mechanism -------------------------------------------------
    use_validity: bool = True      # off: the usual baseline (score threshold + max-age)
    alpha_legit: float = 25.0      # α_legit: confirm once f_t > α_legit  [score units]
    validity_score: ValidityScore = "paper"  # "paper": s; "code": max(s, 1)
    score_floor: float = 0.01      # paper mode: s <= score_floor is used as score_floor
                                   # (the formula needs s > 0; see docs/tracker.md)
    # --- E. cache / termination -----------------------------------------------------------
    sigma_est_certainty: float = 4.0   # σ_est_certainty: drop a track when P_xx or P_yy exceeds it
    certainty_as: CertaintyAs = "variance"  # "variance": P_xx > σ_est (code, m²);
                                            # "std": sqrt(P_xx) > σ_est (m)
    # --- baseline used when use_validity=False (CasTrack / AB3DMOT style) ----------------
    baseline_score_threshold: float = 0.0  # keep detections with score >= this
    baseline_max_age: int = 12             # terminate after this many frames unmatched
    # --- output ---------------------------------------------------------------------------
    output: Output = "online"          # "online": reported from the confirming frame on;
                                       # "retrospective": every frame of ever-confirmed tracks
    report_box: ReportBox = "filtered" # matched tracks report the filtered state or the detection
    report_coasting: bool = False      # also report confirmed tracks on frames with no detection
                                       # (their prediction); the authors' code reports only
                                       # detected objects (processDetectedObjectsOnly = true)

    def __post_init__(self) -> None:
        _check_types(self)
        _check_choice(self, "association", ("hungarian", "greedy"))
        _check_choice(self, "hungarian_cost", ("clipped", "max_matches"))
        _check_choice(self, "validity_score", ("paper", "code"))
        _check_choice(self, "output", ("online", "retrospective"))
        _check_choice(self, "report_box", ("filtered", "detection"))
        _check_choice(self, "certainty_as", ("variance", "std"))
        _check_choice(self, "dt_model", ("constant", "range"))
        _check_choice(self, "bounds", ("paper", "code"))
        for name in ("sigma", "dt", "sigma_est_certainty", "score_floor"):
            if not getattr(self, name) > 0:
                raise ValueError(f"TrackerConfig.{name}: expected > 0, "
                                 f"got {getattr(self, name)!r}")
        for name in ("dt_var_x", "dt_var_y", "dt_var_x_r2", "dt_var_y_r2", "r_var", "p0_pos",
                     "p0_vel", "p0_acc", "q_v", "q_a"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"TrackerConfig.{name}: expected >= 0, "
                                 f"got {getattr(self, name)!r}")
        if self.alpha_conf > self.alpha_nconf:
            raise ValueError("TrackerConfig: the gate needs alpha_conf <= alpha_nconf, got "
                             f"{self.alpha_conf} > {self.alpha_nconf}")

    def replace(self, **changes: Any) -> TrackerConfig:
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"TrackerConfig: unknown field(s) {sorted(unknown)}; "
                             f"known: {[f.name for f in fields(self)]}")
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# The range of each int field, checked with its type: the tracker keeps counts in int64 (and
# the numba kernels in machine integers), so an unbounded integer (2**70) would be an
# OverflowError deep in a step instead of one message naming the field. A day at 10 Hz is
# 864,000 frames.
INT_RANGES: dict[str, tuple[int, int]] = {
    "baseline_max_age": (0, 1_000_000),      # [frames]
}


def _check_types(cfg: TrackerConfig) -> None:
    """bool fields take only True/False (not "no"), int fields integers within INT_RANGES,
    float fields finite numbers; a wrong type or range is a ValueError naming the field (and
    the bound), never a TypeError or OverflowError further on."""
    import math
    import numbers

    for f in fields(cfg):
        v, kind = getattr(cfg, f.name), f.type
        is_bool = isinstance(v, bool) or type(v).__name__ == "bool_"   # numpy's too
        if kind == "bool":
            ok, want = is_bool, "true or false"
        elif kind == "int":
            ok, want = isinstance(v, numbers.Integral) and not is_bool, "an integer"
        elif kind == "float":
            ok = isinstance(v, numbers.Real) and not is_bool and math.isfinite(v)
            want = "a finite number"
        else:
            continue          # Literal choices: _check_choice
        if not ok:
            raise ValueError(f"TrackerConfig.{f.name}: expected {want}, got {v!r}")
        if kind == "int":
            lo, hi = INT_RANGES[f.name]
            if not lo <= v <= hi:
                raise ValueError(f"TrackerConfig.{f.name}: expected an integer from {lo:,} to "
                                 f"{hi:,}, got {v!r}")


def _check_choice(cfg: TrackerConfig, name: str, choices: tuple[str, ...]) -> None:
    if getattr(cfg, name) not in choices:
        raise ValueError(f"TrackerConfig.{name}: expected one of {list(choices)}, "
                         f"got {getattr(cfg, name)!r}")


# Paper appendix table (and the authors' code): σ (EclTh), α_legit (GhostRemTh),
# α_nconf (ConfTh), α_conf (ConfThConfirmed), D_t = diag(XVar, YVar).
PRESETS: dict[str, dict[str, Any]] = {
    "casa":      dict(sigma=3.0, alpha_legit=25.0, alpha_nconf=0.0, alpha_conf=0.0,
                      dt_var_x=0.034966, dt_var_y=0.019720),
    "pointrcnn": dict(sigma=4.0, alpha_legit=35.0, alpha_nconf=0.0, alpha_conf=0.0,
                      dt_var_x=0.030874, dt_var_y=0.009379),
    "pvrcnn":    dict(sigma=2.0, alpha_legit=20.0, alpha_nconf=0.5, alpha_conf=0.5,
                      dt_var_x=0.036383, dt_var_y=0.013067),
    "virconv":   dict(sigma=4.0, alpha_legit=20.0, alpha_nconf=0.0, alpha_conf=-1.0,
                      dt_var_x=0.017221, dt_var_y=0.005901),
    "second":    dict(sigma=3.0, alpha_legit=10.0, alpha_nconf=-1.0, alpha_conf=-2.0,
                      dt_var_x=0.039156, dt_var_y=0.014357),
    # Online presets, not the paper's: tuned by `robmot tune` on KITTI train-minus-val (HOTA,
    # 200 trials, seed 0, 2 workers; start: the appendix preset, output=online fixed, D_t
    # kept). Their val scores: reports/online_tuning. Redo one (or all four: robmot tune-online):
    #   robmot tune --detections data/kitti/detections/casa --calib data/kitti/calib \
    #       --preset casa --set output=online --workers 2 --out casa-online.yaml
    "casa-online":      dict(sigma=3.671, alpha_legit=0.8314, alpha_nconf=0.9444,
                             alpha_conf=0.05601, sigma_est_certainty=17.05, score_floor=0.3342,
                             dt_var_x=0.034966, dt_var_y=0.019720, output="online"),
    "pointrcnn-online": dict(sigma=4.636, alpha_legit=4.329, alpha_nconf=1.617,
                             alpha_conf=0.6113, sigma_est_certainty=34.5, score_floor=0.0475,
                             dt_var_x=0.030874, dt_var_y=0.009379, output="online"),
    "pvrcnn-online":    dict(sigma=5.229, alpha_legit=1.007, alpha_nconf=1.416,
                             alpha_conf=0.9823, sigma_est_certainty=24.23, score_floor=6.038,
                             dt_var_x=0.036383, dt_var_y=0.013067, output="online"),
    "second-online":    dict(sigma=3.073, alpha_legit=0.06576, alpha_nconf=0.0757,
                             alpha_conf=-0.788, sigma_est_certainty=15.15, score_floor=0.01668,
                             dt_var_x=0.039156, dt_var_y=0.014357, output="online"),
}


def preset(name: str, **overrides: Any) -> TrackerConfig:
    """The configuration of preset `name` (a detector's appendix-table row, or a tuned
    `<detector>-online` one), with optional field overrides.

    The baseline score threshold defaults to the preset's α_nconf (the gate's own floor)."""
    try:
        base = PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; known: {sorted(PRESETS)}") from None
    kw: dict[str, Any] = dict(base, baseline_score_threshold=base["alpha_nconf"])
    return TrackerConfig(**kw).replace(**overrides) if overrides else TrackerConfig(**kw)


# Named variants the testbed uses: name -> overrides applied on top of a preset.
VARIANTS: dict[str, dict[str, bool | str]] = {
    "robmot": {},
    "robmot-no-dt": {"use_dt_noise": False},
    "robmot-no-validity": {"use_validity": False},
    # σ_est_certainty read literally as 4 m (std) instead of the code's 4 m² (variance)
    "robmot-std": {"certainty_as": "std"},
    # the authors' C++ choices, all at once. Its rows on KITTI also need two input/output
    # choices outside the tracker, which `robmot track --tracker robmot-code` makes: track the
    # bottom face's centre (sim.io.kitti point="bottom") and write its output rule and
    # projected 2D boxes (sim/cli/track.py, sim/io/camera.py); tests/sim/kitti/test_authors_cpp.py
    "robmot-code": {"association": "greedy", "validity_score": "code", "output": "retrospective",
                    "report_box": "detection", "bounds": "code"},
}
