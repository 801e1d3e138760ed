"""Fitted detector profiles: what a tracker is sensitive to, measured on labelled real data.

A fitted profile is a readable YAML file of numbers (``robmot fit-profile`` writes it from a
labels folder and a real detector's files; ``noise.profile`` takes a built-in name or a path to
one). Every number is defined against the testbed's own geometry (sim/sensor/visibility.py), so
the same profile drives a KITTI replay and a scripted, SUMO or highway-env scene:

``detection``   P(detected | range bin, visible-fraction bin) of a Car, a separate column for
                boxes the geometry calls hidden (used where the sensor says `detect_hidden`:
                replays, whose labelled boxes the labeller saw), the detector's point-cloud crop
                (a logistic cut in |LiDAR x| and a hard |y| limit), a factor per other vehicle
                kind, and the persistence ρ of a per-object latent AR(1) deciding detection
                (detected when Φ(w_t) < p_t: a hard object stays hard from frame to frame).
``true_scores`` quantile tables of true-positive scores per range bin and visible-fraction
                class, drawn at a per-object persistent level.
``localisation`` detection − truth: bias and variance a + b·r² per LiDAR axis (D_t and its range
                dependence; `dt_var_x/y` are the paper's pooled variances), height, relative size
                and yaw errors, heading flips, and the persistence of position and size errors;
                the factor on the drawn errors (`error_scale`, optionally per range bin:
                `error_scale_by_range`) and a per-object scale the channels share
                (`volatility`, optional).
``false_boxes`` detections matched to no labelled vehicle and outside DontCare regions (with a
                head_start section: nor leading into a label track's first box):
                single-frame clutter and ghost runs (false boxes linked frame to frame within
                `link_gate_m`, up to `max_gap` frames missing): births a frame, run lengths,
                appear probability, score tables, where they are (range and bearing
                histograms, bearing as a fraction of the field of view), their box sizes; rates
                are per frame of a `fov_deg` view and scale with the simulated sensor's.
``duplicates``  a second detection of a detected vehicle: probability, offset, scores.
``head_start``  (optional) the detector's head start before a KITTI label track begins: per
                range bin of the label's first box, the share of Car label tracks whose car the
                detector already reports before its label starts (the tracker already holds a
                track on it, born on the unlabelled boxes), and quantile tables of that run's
                length [frames],
                capped at `max_frames`. A KITTI replay (sim/truth/kitti.py) extends a label
                track backwards by a drawn head start; a profile without the section has none.

`validate` checks every field (present, numeric, in range, tables the right shape and
monotone) and names the file and the field of the first problem.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import yaml
from scipy.special import ndtr

from sim.base.fields import Fields
from sim.io.files import plain, read_yaml_file, write_atomic
from sim.sensor.config import MAX_FALSE_PER_FRAME
from sim.sensor.tables import LEVELS

FORMAT = "robmot-detector-profile/2"
# The resource bound on a profile's per-frame false-box rates (a Poisson mean: 1e6 would be a
# MemoryError, 67 GiB, minutes on; the fitted detectors' rates are 1-10 a frame) is the
# sensor's one bound, sim.sensor.config.MAX_FALSE_PER_FRAME.
KIND_FACTORS = ("van", "truck", "bus")   # fitted per kind; car and parked are 1, motorcycle 1


@dataclass(frozen=True)
class Persistence:
    """A per-object latent standard normal, the sum of a slow and a fast AR(1):
    w_t = sqrt(weight)·s_t + sqrt(1 − weight)·f_t, s_t = ρ_slow s_{t−1} + sqrt(1 − ρ_slow²) ε,
    likewise f_t; its correlation k frames apart is weight·ρ_slow^k + (1 − weight)·ρ_fast^k
    (real detectors remember an object for tens of frames: one AR(1) forgets too fast)."""

    weight_slow: float
    rho_slow: float
    rho_fast: float

    def acf(self, lag):
        lag = np.asarray(lag, dtype=float)
        return self.weight_slow * self.rho_slow ** lag + (1 - self.weight_slow) * \
            self.rho_fast ** lag


STILL = Persistence(0.0, 0.0, 0.0)   # independent from frame to frame

_GH = np.polynomial.hermite_e.hermegauss(48)          # nodes and weights for N(0, 1)
_GH_W = _GH[1] / _GH[1].sum()
_VOL_GRID = np.linspace(-40.0, 40.0, 8001)
_VOL_CDF: dict = {}


def volatile_cdf(x, kappa: float) -> np.ndarray:
    """F(x) = E_v[Φ(x·exp(−κ v))], v ~ N(0, 1): the CDF of exp(κ v)·e for independent standard
    normals v and e (tabulated per κ, interpolated; κ = 0 is Φ)."""
    x = np.asarray(x, float)
    if kappa <= 0:
        return ndtr(x)
    k = round(float(kappa), 6)
    if k not in _VOL_CDF:
        if len(_VOL_CDF) > 64:
            _VOL_CDF.clear()
        _VOL_CDF[k] = ndtr(_VOL_GRID[:, None] * np.exp(-k * _GH[0])[None, :]) @ _GH_W
    return np.interp(x, _VOL_GRID, _VOL_CDF[k])


@dataclass(frozen=True)
class Detection:
    range_edges_m: tuple        # lower edges of the range bins [m]; the last bin is open
    visible_edges: tuple        # lower edges of the visible-fraction bins (v > 0)
    p: tuple                    # (R, V) P(detected | range bin, visible bin), Car
    n: tuple                    # (R, V) labelled boxes behind each cell
    p_hidden: tuple             # (R,) P(detected | v = 0): boxes the geometry calls hidden
    n_hidden: tuple             # (R,)
    crop_x_m: float             # the detector's crop: P × σ((crop_x − |x|) / crop_scale) [m]
    crop_scale_m: float         # [m]
    crop_y_m: float             # and nothing beyond |y| > crop_y [m]
    kinds: dict                 # factor on P per other vehicle kind (van, truck, bus)
    persistence: Persistence    # of the latent deciding detection, frame to frame
    score_coupling: float = 0.0  # c in [0, 1): the true-score latent's innovations are
                                # −c·(the detection latent's) + sqrt(1 − c²)·own, so a car
                                # near a miss also scores low (0: independent, the profiles
                                # before docs/sim_to_real_gap.md; written only when set)
    score_from_margin: float = 0.0  # λ in [0, 1]: the true-score latent is
                                # sqrt(λ)·Φ⁻¹(1 − Φ(w)/p) + sqrt(1 − λ)·(its own), w the
                                # detection latent, p the box's P(detected): a car close to
                                # being missed scores lowest (0: as before; written only when set)


@dataclass(frozen=True)
class TrueScores:
    """True-positive scores by range bin and visible-fraction class: one quantile table per
    cell, drawn at the level Φ(z) of a per-object persistent latent z (a hard object keeps
    scoring low). Real scores fall off with range in no straight line (flat to 40 m, then
    steeply), so a cell table, not a slope."""

    range_edges_m: tuple        # lower edges [m]; the last bin is open
    visible_edges: tuple        # lower edges of the visible-fraction classes
    quantiles: tuple            # (R, V) tables of native scores at LEVELS
    n: tuple                    # (R, V) true positives behind each table (a sparse cell
                                # pools its range bin, then everything)
    persistence: Persistence    # of the per-object level
    pairs: int                  # true positives behind the fit


ERROR_CHANNELS = ("x", "y", "z", "l", "w", "h", "yaw")


@dataclass(frozen=True)
class Localisation:
    """detection − truth of true positives, LiDAR frame. Each error is drawn from a quantile
    table (the real errors are heavy-tailed) chosen by the box's class — how low its score is
    for its range and visibility (the level of its score in its true_scores table) and how
    visible it is: a detector's low-score boxes are its badly placed ones, its high-score boxes
    are nearly exact — at the level Φ(e) of a per-object latent normal e. The seven latents
    (x, y, z, l, w, h, yaw) are correlated as `correlation` says (a Gaussian copula: a box
    detected too long is also centred too far, its near face stays) and persist over frames."""

    var_x_m2: float             # σ_x(r)² = a + b r² of the centred error along LiDAR x: a [m²]
    var_x_r2: float             # b [m² / m²]
    var_y_m2: float
    var_y_r2: float
    dt_var_x: float             # the paper's D_t: pooled population variance per axis [m²]
    dt_var_y: float
    level_edges: tuple          # lower edges of the score-level classes
    visible_edges: tuple        # lower edges of the visible-fraction classes
    tables: dict                # channel -> (S, V) quantile tables at LEVELS: x, y of
                                # (detection − truth) / σ(r); z [m]; l, w, h of detection /
                                # truth − 1; yaw [rad] (flips excluded)
    n: tuple                    # (S, V) true positives behind each class
    yaw_flip_prob: float        # heading reported reversed (error > 90°)
    error_scale: float          # the drawn errors are applied times this: the residuals
                                # against labels hold the labels' own error too, which a
                                # replay on those labels would count twice (fitted: boxes drawn
                                # so meet the labels' 2D boxes as the real detections do)
    correlation: tuple          # 7 × 7 correlation of the latents (ERROR_CHANNELS order)
    persistence_xy: Persistence
    persistence_z: Persistence
    persistence_size: Persistence
    persistence_yaw: Persistence
    summary: dict               # means and spreads, for reading (the tables are what is used)
    error_scale_range_edges_m: tuple = ()   # lower edges [m] of the range bins of
    error_scale_by_range: tuple = ()        # error_scale per bin, in place of the pooled one
                                # (fitted as error_scale is, per range bin of the label box: a
                                # real detector's box sits better on a near car's image and
                                # worse on a far one's than the tables' range model gives);
                                # empty: error_scale at every range
    volatility: float = 0.0     # κ >= 0: the seven latents share a per-object scale
                                # exp(κ·v), v a persistent latent normal, and enter the tables
                                # at volatile_cdf(exp(κ v)·e, κ) (still uniform: the tables
                                # stay exact): a car the detector places badly it keeps placing
                                # badly, in every channel (0: Φ(e), the profiles before)
    persistence_volatility: Persistence = STILL   # of v

    def scale_at(self, r) -> np.ndarray:
        """The factor on the drawn errors of boxes at range r [m] (an array)."""
        r = np.asarray(r, float)
        if not self.error_scale_by_range:
            return np.full(r.shape, self.error_scale)
        k = np.clip(np.searchsorted(self.error_scale_range_edges_m, r, side="right") - 1, 0,
                    len(self.error_scale_by_range) - 1)
        return np.asarray(self.error_scale_by_range, float)[k]


@dataclass(frozen=True)
class Place:
    """Where false boxes are: range histogram (uniform within a bin), bearing histogram over
    the field of view (0 = its right edge, 1 = its left), box size and centre height."""

    range_edges_m: tuple        # bin edges [m] (len = len(range_p) + 1)
    range_p: tuple
    bearing_p: tuple            # equal bins over the field of view
    size_mean_m: tuple          # l, w, h [m]
    size_sd_m: tuple
    z_mean_m: float             # box centre height in the LiDAR frame [m]
    z_sd_m: float


@dataclass(frozen=True)
class GhostClass:
    """Ghost runs of one band of mean score (their rank among runs, low to high)."""

    share: float                # of the births
    lengths: tuple              # P(length = 2, 3, ..., len + 1 frames); the last is the tail
    tail_mean: float            # mean length of the runs in the tail bin [frames]
    appear_prob: float          # an inner frame of a run has a box
    scores: tuple               # quantiles at LEVELS of the boxes of these runs
    place: Place              # where these runs start


@dataclass(frozen=True)
class FalseBoxes:
    fov_deg: float              # the view the rates were measured in [deg]
    link_gate_m: float          # runs: false boxes linked frame to frame within this [m]
    max_gap: int                # ... with up to this many frames missing
    clutter_per_frame: float    # runs of one box
    clutter_scores: tuple       # quantiles at LEVELS
    clutter_place: Place
    ghost_births_per_frame: float   # runs of two frames or more
    ghost_classes: tuple        # GhostClass per band of the runs' mean score level: a run
                                # that scores high is also a long one (an unlabelled car)
    ghost_persistence: Persistence  # of a run's probit level, frame to frame
    dontcare_per_frame: float   # false boxes inside DontCare regions (not simulated)


@dataclass(frozen=True)
class Duplicates:
    prob: float                 # a detected vehicle gets a second box
    offset_sigma_m: float       # BEV offset from the first box, per axis [m]
    scores: tuple               # quantiles at LEVELS


@dataclass(frozen=True)
class HeadStart:
    """The detector reports a car before its KITTI label track begins (fitted on the profile's
    own label tracks; docs/sim_to_real_gap.md, section 2)."""

    range_edges_m: tuple        # lower edges of the bins of the label's first-box range [m];
                                # the last bin is open
    share: tuple                # (R,) P(a Car label track has a head start | range bin)
    n: tuple                    # (R,) label tracks behind each share (those not starting at 0)
    lengths: tuple              # (R, len(LEVELS)) quantiles of the head start's length [frames]
                                # given one (a bin with fewer than `min_heads` takes the pooled)
    n_heads: tuple              # (R,) head starts in each bin
    max_frames: int             # a drawn length is rounded, then capped at this [frames]
    min_heads: int              # fewer head starts in a bin: its length table is the pooled one
    method: str                 # how it was measured (where the numbers came from)
    dontcare_share: float = 0.0  # P(the labels cover a head start with DontCare regions): the
                                # real labeller often marked a car DontCare before labelling it,
                                # so the real detector's early boxes of it are not scored; a
                                # replay writes such a head start's boxes as DontCare rows


@dataclass(frozen=True)
class FittedProfile:
    name: str
    source: dict                # where the numbers came from
    detection: Detection
    true_scores: TrueScores
    localisation: Localisation
    false_boxes: FalseBoxes
    duplicates: Duplicates
    head_start: HeadStart | None = None   # absent: a replay's car exists from its first label
    path: str = ""              # the file it was read from

    # what the rest of the testbed reads of any profile
    @property
    def dt_var_x(self) -> float:        # jitter variance at range 0 [m²] (the oracle's)
        return self.localisation.var_x_m2

    @property
    def dt_var_y(self) -> float:
        return self.localisation.var_y_m2

    @property
    def derived(self) -> str:
        return str(self.source.get("summary", ""))

    @property
    def score_min(self) -> float:
        return min(min(t[0] for row in self.true_scores.quantiles for t in row),
                   self.false_boxes.clutter_scores[0],
                   min(c.scores[0] for c in self.false_boxes.ghost_classes))

    @property
    def score_max(self) -> float:
        return max(max(t[-1] for row in self.true_scores.quantiles for t in row),
                   self.false_boxes.clutter_scores[-1],
                   max(c.scores[-1] for c in self.false_boxes.ghost_classes))

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("path")
        for key in ("score_coupling", "score_from_margin"):
            if not d["detection"][key]:
                d["detection"].pop(key)              # files without it read as 0
        if not d["localisation"]["volatility"]:
            for key in ("volatility", "persistence_volatility"):
                d["localisation"].pop(key)           # files without it: κ = 0
        if not d["localisation"]["error_scale_by_range"]:
            for key in ("error_scale_range_edges_m", "error_scale_by_range"):
                d["localisation"].pop(key)           # files without it: error_scale
        if d["head_start"] is None:
            d.pop("head_start")                          # files without it: no head start
        return {"format": FORMAT, **plain(d)}


# ----------------------------------------------------------------------------------------
# YAML: write readable, read with one clear error

_COMMENTS = {
    "source": "where the numbers came from",
    "detection": "P(detected | range, visible fraction) of a Car; its crop; other kinds; "
                 "persistence",
    "true_scores": "true-positive scores: a quantile table per range bin and visible class; "
                   "persistence",
    "localisation": "detection - truth in the LiDAR frame: D_t and its range dependence, "
                    "height, size, yaw",
    "false_boxes": "detections matched to no labelled vehicle, outside DontCare regions: "
                   "clutter and ghost runs",
    "duplicates": "second boxes of a detected vehicle",
    "head_start": "the detector reports a car before its label track begins: share and length "
                  "[frames] per range bin of the label's first box",
}


def dump_profile(profile: FittedProfile) -> str:
    """The profile as YAML text: one commented block per section, lists on one line."""
    d = profile.to_dict()
    out = [f"# robmot detector profile '{profile.name}' (sim/sensor/fitted.py explains every "
           "field)", f"format: {FORMAT}", f"name: {profile.name}",
           f"levels: {yaml.safe_dump(list(LEVELS), default_flow_style=True, width=1000).strip()}"
           "   # probability levels of every quantile table"]
    for key in ("source", "detection", "true_scores", "localisation", "false_boxes",
                "duplicates", "head_start"):
        if key not in d:
            continue
        out.append(f"# --- {key}: {_COMMENTS[key]}")
        out.append(yaml.safe_dump({key: _rounded(d[key])}, sort_keys=False, width=100,
                                  default_flow_style=None).rstrip())
    return "\n".join(out) + "\n"


def _rounded(x):
    if isinstance(x, float):
        return float(f"{x:.6g}")
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_rounded(v) for v in x]
    return x


def write_profile(path, profile: FittedProfile) -> None:
    write_atomic(path, dump_profile(profile))


_CACHE: dict = {}


def read_profile(path) -> FittedProfile:
    """A profile file, validated (cached by path and modification time)."""
    p = Path(path)
    try:
        key = (str(p.resolve()), p.stat().st_mtime_ns)
    except OSError:
        key = None
    if key is not None and key in _CACHE:
        return _CACHE[key]
    data, _ = read_yaml_file(p, "an existing detector profile file (robmot fit-profile writes "
                                "one)")
    prof = profile_from_dict(data, where=str(p))
    if key is not None:
        _CACHE[key] = prof
    return prof


def profile_from_dict(data, where: str) -> FittedProfile:
    f = Fields(data, where, "", ("format", "name", "levels", "source", "detection",
                                 "true_scores", "localisation", "false_boxes", "duplicates",
                                 "head_start"))
    fmt = f.string("format")
    if fmt != FORMAT:
        raise f.error("format", FORMAT, fmt)
    lev = f.raw("levels")
    if not isinstance(lev, list) or len(lev) != len(LEVELS) or \
            not np.allclose(np.asarray(lev, dtype=float), LEVELS):
        raise f.error("levels", f"the {len(LEVELS)} levels {list(LEVELS)}")
    prof = FittedProfile(
        name=f.string("name"), source=f.mapping("source"),
        detection=_detection(f.sub("detection", _names(Detection))),
        true_scores=_true_scores(f.sub("true_scores", _names(TrueScores))),
        localisation=_localisation(f.sub("localisation", _names(Localisation))),
        false_boxes=_false_boxes(f.sub("false_boxes", _names(FalseBoxes))),
        duplicates=_duplicates(f.sub("duplicates", _names(Duplicates))),
        head_start=head_start_from(f, "head_start") if f.has("head_start") else None,
        path=where)
    return prof


def _names(cls) -> tuple:
    return tuple(x.name for x in fields(cls))


def _prob(f, key):
    return f.number(key, lo=0.0, hi=1.0)


def _rho(f, key):
    return f.number(key, lo=0.0, hi=0.999)


def _persistence(f, key) -> Persistence:
    g = f.sub(key, _names(Persistence))
    p = Persistence(weight_slow=g.number("weight_slow", lo=0.0, hi=1.0),
                    rho_slow=_rho(g, "rho_slow"), rho_fast=_rho(g, "rho_fast"))
    return p


def _table(f, key, n=None, **kw) -> tuple:
    return _checked(f, key, f.raw(key), n, **kw)


def _checked(f, name, v, n=None, *, lo=None, hi=None, increasing=False, monotone=False,
             positive=False) -> tuple:
    """A list of n finite numbers with the stated bounds; else one error naming f's `name`."""
    want = (f"a list of {n} numbers" if n else "a list of numbers") + \
        (f" in [{lo:g}, {hi:g}]" if lo is not None and hi is not None else
         f" >= {lo:g}" if lo is not None else "") + \
        (", strictly increasing" if increasing else ", non-decreasing" if monotone else "") + \
        (", all > 0" if positive else "")
    shown = v if not isinstance(v, list) or len(v) < 8 else f"{len(v)} items"
    if not isinstance(v, list) or (n is not None and len(v) != n) or not v or \
            not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                    for x in v):
        raise f.error(name, want, shown)
    a = np.asarray(v, dtype=float)
    if (lo is not None and np.any(a < lo)) or (hi is not None and np.any(a > hi)) or \
            (increasing and np.any(np.diff(a) <= 0)) or (monotone and np.any(np.diff(a) < 0)) or \
            (positive and np.any(a <= 0)):
        raise f.error(name, want, shown)
    return tuple(float(x) for x in a)


def _quantiles(f, key) -> tuple:
    return _table(f, key, len(LEVELS), monotone=True)


def _histogram(f, key, n=None) -> tuple:
    p = _table(f, key, n, lo=0.0, hi=1.0)
    if abs(sum(p) - 1.0) > 1e-3:
        raise f.error(key, "probabilities that sum to 1", f"sum {sum(p):.4f}")
    return p


def _detection(f) -> Detection:
    redges = _table(f, "range_edges_m", lo=0.0, increasing=True)
    vedges = _table(f, "visible_edges", lo=0.0, hi=1.0, increasing=True)
    if redges[0] != 0.0 or vedges[0] != 0.0:
        raise f.error("range_edges_m" if redges[0] != 0.0 else "visible_edges",
                      "lower edges starting at 0")
    tables = {}
    for key, bounds in (("p", dict(lo=0.0, hi=1.0)), ("n", dict(lo=0.0))):
        rows = f.items(key)
        if len(rows) != len(redges):
            raise f.error(key, f"{len(redges)} rows (one per range bin)", f"{len(rows)} rows")
        tables[key] = tuple(_checked(f, f"{key}[{i}]", row, len(vedges), **bounds)
                            for i, row in enumerate(rows))
    p, n = tables["p"], tables["n"]
    kinds = f.mapping("kinds")
    for k in KIND_FACTORS:
        v = kinds.get(k)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not 0 <= v <= 1:
            raise f.error(f"kinds.{k}", "a factor in [0, 1]", v)
    extra = set(kinds) - set(KIND_FACTORS)
    if extra:
        raise f.error(f"kinds.{sorted(extra)[0]}", f"one of {list(KIND_FACTORS)}")
    return Detection(
        range_edges_m=redges,
        visible_edges=vedges,
        p=p,
        n=n,
        p_hidden=_table(f, "p_hidden", len(redges), lo=0.0, hi=1.0),
        n_hidden=_table(f, "n_hidden", len(redges), lo=0.0),
        crop_x_m=f.number("crop_x_m", gt=0),
        crop_scale_m=f.number("crop_scale_m", gt=0),
        crop_y_m=f.number("crop_y_m", gt=0),
        kinds={k: float(kinds[k]) for k in KIND_FACTORS},
        persistence=_persistence(f, "persistence"),
        score_coupling=f.number("score_coupling", 0.0, lo=0.0, hi=0.999),
        score_from_margin=f.number("score_from_margin", 0.0, lo=0.0, hi=1.0),
    )


def _true_scores(f) -> TrueScores:
    redges = _table(f, "range_edges_m", lo=0.0, increasing=True)
    vedges = _table(f, "visible_edges", lo=0.0, hi=1.0, increasing=True)
    out = {}
    for key in ("quantiles", "n"):
        rows = f.items(key)
        if len(rows) != len(redges):
            raise f.error(key, f"{len(redges)} rows (one per range bin)", f"{len(rows)} rows")
        cells = []
        for i, row in enumerate(rows):
            if not isinstance(row, list) or len(row) != len(vedges):
                raise f.error(f"{key}[{i}]", f"{len(vedges)} entries (one per visible class)",
                              _type_name(row))
            if key == "n":
                cells.append(_checked(f, f"n[{i}]", row, len(vedges), lo=0.0))
            else:
                cells.append(tuple(_checked(f, f"quantiles[{i}][{j}]", t, len(LEVELS),
                                            monotone=True) for j, t in enumerate(row)))
        out[key] = tuple(cells)
    return TrueScores(range_edges_m=redges, visible_edges=vedges, quantiles=out["quantiles"],
                      n=out["n"], persistence=_persistence(f, "persistence"),
                      pairs=f.number("pairs", lo=0, integer=True))


def _type_name(v) -> str:
    return f"{len(v)} entries" if isinstance(v, list) else type(v).__name__


def _scale_by_range(f) -> dict:
    """The optional error_scale_range_edges_m / error_scale_by_range pair, checked."""
    has = [f.has(k) for k in ("error_scale_range_edges_m", "error_scale_by_range")]
    if not any(has):
        return {}
    if not all(has):
        missing = "error_scale_by_range" if has[0] else "error_scale_range_edges_m"
        raise f.error(missing, "both error_scale_range_edges_m and error_scale_by_range, "
                      "or neither")
    edges = _table(f, "error_scale_range_edges_m", lo=0.0, increasing=True)
    if edges[0] != 0.0:
        raise f.error("error_scale_range_edges_m", "lower edges starting at 0")
    scales = _table(f, "error_scale_by_range", len(edges), lo=0.0, hi=5.0, positive=True)
    return {"error_scale_range_edges_m": edges, "error_scale_by_range": scales}


def _localisation(f) -> Localisation:
    nn = dict(lo=0.0)
    ledges = _table(f, "level_edges", lo=0.0, hi=1.0, increasing=True)
    vedges = _table(f, "visible_edges", lo=0.0, hi=1.0, increasing=True)
    tables = f.mapping("tables")
    extra = set(tables) - set(ERROR_CHANNELS)
    if extra:
        raise f.error(f"tables.{sorted(extra)[0]}", f"one of {list(ERROR_CHANNELS)}")
    out = {}
    for ch in ERROR_CHANNELS:
        rows = tables.get(ch)
        if not isinstance(rows, list) or len(rows) != len(ledges) or \
                not all(isinstance(r, list) and len(r) == len(vedges) for r in rows):
            raise f.error(f"tables.{ch}", f"{len(ledges)} rows (score-level classes) of "
                          f"{len(vedges)} quantile tables (visible classes)")
        out[ch] = tuple(tuple(_checked(f, f"tables.{ch}[{i}][{j}]", t, len(LEVELS), monotone=True)
                              for j, t in enumerate(row)) for i, row in enumerate(rows))
    n_rows = f.items("n")
    if len(n_rows) != len(ledges):
        raise f.error("n", f"{len(ledges)} rows", f"{len(n_rows)} rows")
    n = tuple(_checked(f, f"n[{i}]", r, len(vedges), lo=0.0) for i, r in enumerate(n_rows))
    rows = f.items("correlation")
    k = len(ERROR_CHANNELS)
    if len(rows) != k:
        raise f.error("correlation", f"a {k} x {k} matrix", f"{len(rows)} rows")
    corr = np.array([_checked(f, f"correlation[{i}]", r, k, lo=-1.0, hi=1.0)
                     for i, r in enumerate(rows)])
    if not np.allclose(corr, corr.T, atol=1e-6) or not np.allclose(np.diag(corr), 1.0) or \
            np.linalg.eigvalsh((corr + corr.T) / 2).min() <= 0:
        raise f.error("correlation", "a symmetric positive-definite correlation matrix")
    return Localisation(
        var_x_m2=f.number("var_x_m2", **nn), var_x_r2=f.number("var_x_r2", **nn),
        var_y_m2=f.number("var_y_m2", **nn), var_y_r2=f.number("var_y_r2", **nn),
        dt_var_x=f.number("dt_var_x", **nn), dt_var_y=f.number("dt_var_y", **nn),
        level_edges=ledges, visible_edges=vedges, tables=out, n=n,
        yaw_flip_prob=_prob(f, "yaw_flip_prob"),
        error_scale=f.number("error_scale", gt=0, hi=5),
        **_scale_by_range(f),
        correlation=tuple(tuple(float(x) for x in r) for r in corr),
        persistence_xy=_persistence(f, "persistence_xy"),
        persistence_z=_persistence(f, "persistence_z"),
        persistence_size=_persistence(f, "persistence_size"),
        persistence_yaw=_persistence(f, "persistence_yaw"),
        volatility=f.number("volatility", 0.0, lo=0.0, hi=3.0),
        persistence_volatility=_persistence(f, "persistence_volatility")
        if f.has("persistence_volatility") else STILL,
        summary=f.mapping("summary", {}))


def _place(f) -> Place:
    g = f
    rp = _histogram(g, "range_p")
    return Place(range_edges_m=_table(g, "range_edges_m", len(rp) + 1, lo=0.0, increasing=True),
                 range_p=rp, bearing_p=_histogram(g, "bearing_p"),
                 size_mean_m=_table(g, "size_mean_m", 3, positive=True),
                 size_sd_m=_table(g, "size_sd_m", 3, lo=0.0),
                 z_mean_m=g.number("z_mean_m"), z_sd_m=g.number("z_sd_m", lo=0))


def _false_boxes(f) -> FalseBoxes:
    births = f.number("ghost_births_per_frame", lo=0)
    if births * 2 > MAX_FALSE_PER_FRAME:      # a ghost run lasts 2 frames or more
        raise f.error("ghost_births_per_frame", f"at most {MAX_FALSE_PER_FRAME // 2:,} (a ghost "
                      f"run lasts >= 2 frames: {MAX_FALSE_PER_FRAME:,} false boxes a frame, the "
                      f"bound a run holds, sim.sensor.config.MAX_FALSE_PER_FRAME)", births)
    return FalseBoxes(
        fov_deg=f.number("fov_deg", gt=0, hi=360), link_gate_m=f.number("link_gate_m", gt=0),
        max_gap=f.number("max_gap", lo=0, integer=True),
        clutter_per_frame=f.number("clutter_per_frame", lo=0, hi=MAX_FALSE_PER_FRAME),
        clutter_scores=_quantiles(f, "clutter_scores"),
        clutter_place=_place(f.sub("clutter_place", _names(Place))),
        ghost_births_per_frame=births,
        ghost_classes=_ghost_classes(f),
        ghost_persistence=_persistence(f, "ghost_persistence"),
        dontcare_per_frame=f.number("dontcare_per_frame", lo=0))


def _ghost_classes(f) -> tuple:
    items = f.items("ghost_classes")
    if not items:
        raise f.error("ghost_classes", "a list of at least one ghost class")
    out = []
    for i, item in enumerate(items):
        g = Fields(item, f.where, f.name(f"ghost_classes[{i}]"), _names(GhostClass))
        lengths = _histogram(g, "lengths")
        out.append(GhostClass(share=_prob(g, "share"), lengths=lengths,
                              tail_mean=g.number("tail_mean", lo=len(lengths) + 1),
                              appear_prob=_prob(g, "appear_prob"), scores=_quantiles(g, "scores"),
                              place=_place(g.sub("place", _names(Place)))))
    if abs(sum(c.share for c in out) - 1.0) > 1e-3:
        raise f.error("ghost_classes", "shares that sum to 1")
    return tuple(out)


def _duplicates(f) -> Duplicates:
    return Duplicates(prob=_prob(f, "prob"), offset_sigma_m=f.number("offset_sigma_m", lo=0),
                      scores=_quantiles(f, "scores"))


def head_start_from(f, key: str) -> HeadStart:
    """The `key` section of Fields f as a HeadStart; one error naming the file and the field."""
    g = f.sub(key, _names(HeadStart))
    redges = _table(g, "range_edges_m", lo=0.0, increasing=True)
    if redges[0] != 0.0:
        raise g.error("range_edges_m", "lower edges starting at 0", list(redges))
    n_bins = len(redges)
    share = _table(g, "share", n_bins, lo=0.0, hi=1.0)
    n, n_heads = (_counts(g, key, n_bins) for key in ("n", "n_heads"))
    max_frames = g.number("max_frames", lo=1, hi=10_000, integer=True)
    rows = g.items("lengths")
    if len(rows) != n_bins:
        raise g.error("lengths", f"{n_bins} rows (one per range bin)", f"{len(rows)} rows")
    lengths = tuple(_checked(g, f"lengths[{i}]", row, len(LEVELS), lo=1.0, hi=float(max_frames),
                             monotone=True) for i, row in enumerate(rows))
    return HeadStart(range_edges_m=redges, share=share, n=n, lengths=lengths, n_heads=n_heads,
                     max_frames=max_frames, min_heads=g.number("min_heads", lo=1, integer=True),
                     method=g.string("method"),
                     dontcare_share=g.number("dontcare_share", 0.0, lo=0.0, hi=1.0))


def _counts(f, key, n) -> tuple:
    v = _table(f, key, n, lo=0.0)
    if any(x != int(x) for x in v):
        raise f.error(key, f"a list of {n} counts (integers >= 0)", list(v))
    return tuple(int(x) for x in v)


def draw_head_starts(hs: HeadStart, r0: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Head start [frames] of label tracks whose first box is at range r0 [m], from uniforms
    u (K, 2): a head start when u[:, 0] < share of its range bin, its length the bin's
    quantile at u[:, 1], rounded and capped at max_frames (0: none)."""
    r0 = np.asarray(r0, dtype=np.float64).reshape(-1)
    k = np.clip(np.searchsorted(np.asarray(hs.range_edges_m), r0, side="right") - 1, 0,
                len(hs.range_edges_m) - 1)
    out = np.zeros(r0.size, np.int64)
    for i in range(r0.size):
        if u[i, 0] < hs.share[k[i]]:
            h = float(np.interp(u[i, 1], LEVELS, hs.lengths[k[i]]))
            out[i] = int(min(max(round(h), 1), hs.max_frames))
    return out
