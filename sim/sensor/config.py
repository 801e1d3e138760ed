"""Typed, frozen configs of the sensor model and the noise layers.

`sensor_from_dict` turns a scenario's `sensor:` mapping into a SensorConfig
(`sim.sensor.profiles.noise_from_dict` its `noise:` mapping into a NoiseConfig, reading the
profile file it names), rejecting unknown fields, wrong types and out-of-range values with a
ConfigError that names the field and what was expected.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from sim.base.errors import ConfigError
from sim.base.fields import config_from_dict, need

# The built-in profiles' names (sim.sensor.profiles.PROFILES holds the profiles): the labelled
# fits of data/profiles, then the retired score-histogram profiles (sim/sensor/em) as
# "<name>-em".
FITTED_PROFILES = ("casa", "pointrcnn", "pvrcnn", "virconv", "second")
PROFILE_NAMES = FITTED_PROFILES + tuple(f"{n}-em" for n in FITTED_PROFILES)

# What a run can hold of false boxes (clutter and ghosts), said up front instead of an out-of-
# memory kill or an ArrowCapacityError. A frame: 5,000 expected false boxes, a pile the
# trackers still step in seconds (robmot's numpy and numba backends both bound a pile, issue 26
# case 23) and whose 256-frame draw block stays under 100 MB. A run: 20 million false boxes
# in all, about 2 GB of detections in memory and in the run folder's tables (each column well
# inside Arrow's 2^31-byte arrays). KITTI's detectors make 0.1-3 a frame.
MAX_FALSE_PER_FRAME = 5_000
MAX_FALSE_PER_RUN = 20_000_000


def false_boxes_per_frame(noise: NoiseConfig) -> dict[str, float]:
    """The expected false boxes a frame the noise fields given set, per field (a null field,
    the profile's own rate, is not counted here: sim.sensor.fitted bounds a profile's)."""
    out = {}
    if noise.clutter_rate is not None:
        out["clutter_rate"] = float(noise.clutter_rate)
    if noise.ghost_birth_rate is not None:
        life = (noise.ghost_lifetime if noise.ghost_lifetime is not None
                else LEGACY_DEFAULTS["ghost_lifetime"])
        out["ghost_birth_rate"] = float(noise.ghost_birth_rate) * float(life)
    return out


@dataclass(frozen=True)
class SensorConfig:
    """Ego-mounted LiDAR: what geometry lets it see and how likely it detects a vehicle."""

    range_max: float = 80.0        # detection / evaluation range from the sensor  [m]
    fov_deg: float = 360.0         # horizontal field of view  [deg]
                                   # (Velodyne 360; KITTI's camera-labelled region ~81)
    fov_centre_deg: float = 0.0    # bearing of the FOV's centre, CCW from LiDAR +x  [deg]
    view: str = "own"              # "own": the fields here; "source": fov_deg, fov_centre_deg
                                   # and range_max as the truth source states them (kitti: the
                                   # labelling camera's FOV and the labels' reach)
    occlusion: str = "height"      # "height": the LiDAR sees over lower boxes (sim/sensor/
                                   # visibility.py); "bev": heights ignored (every box
                                   # occludes to the sky, the first testbed's model)
    detect_hidden: bool = False    # detect boxes the geometry calls hidden at a fitted
                                   # profile's rate for such labelled boxes: for replays, whose
                                   # every labelled box the labeller saw; elsewhere hidden is
                                   # hidden
    min_visible: float = 0.1       # evaluable needs visible fraction >= this  [0..1]
    n_bins: int = 1440             # angular bins of the BEV depth buffer over 360°  [count]
    # the detection logistic of the retired "-em" profiles (sim/sensor/em/scores.py); a fitted
    # profile has its own table and leaves these unread
    p_max: float = 0.95            # detection probability, near and fully visible  [0..1]
    p_range_half: float = 65.0     # range where p_det falls to p_max/2  [m]
    p_range_scale: float = 8.0     # logistic width of the fall-off in range  [m]
    p_visible_half: float = 0.25   # visible fraction where p_det falls to p_max/2  [0..1]
    p_visible_scale: float = 0.07  # logistic width of the fall-off in visible fraction  [0..1]

    def __post_init__(self):
        need(self.range_max > 0, "range_max", "> 0 [m]", self.range_max)
        need(0 < self.fov_deg <= 360, "fov_deg", "in (0, 360] [deg]", self.fov_deg)
        need(-180 <= self.fov_centre_deg <= 180, "fov_centre_deg", "in [-180, 180] [deg]",
             self.fov_centre_deg)
        need(self.view in ("own", "source"), "view", "own or source", self.view)
        need(self.occlusion in ("bev", "height"), "occlusion", "bev or height", self.occlusion)
        need(0 <= self.min_visible <= 1, "min_visible", "in [0, 1]", self.min_visible)
        need(36 <= self.n_bins <= 100_000, "n_bins", "an integer in [36, 100000]", self.n_bins)
        need(0 <= self.p_max <= 1, "p_max", "in [0, 1]", self.p_max)
        need(self.p_range_half > 0, "p_range_half", "> 0 [m]", self.p_range_half)
        need(self.p_range_scale > 0, "p_range_scale", "> 0 [m]", self.p_range_scale)
        need(0 <= self.p_visible_half <= 1, "p_visible_half", "in [0, 1]", self.p_visible_half)
        need(self.p_visible_scale > 0, "p_visible_scale", "> 0", self.p_visible_scale)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class NoiseConfig:
    """Noise layers over the perfect sensor, on one detector profile's native score scale.

    A field left null takes the profile's value: a fitted profile's (sim/sensor/fitted.py), or
    for the retired score-histogram profiles (sim/sensor/em) the fixed value in
    LEGACY_DEFAULTS."""

    profile: str = "casa"               # a built-in name (PROFILES: casa, pointrcnn, pvrcnn,
                                        # virconv, second = the labelled fits; casa-em, ... =
                                        # the older unlabelled ones) or a profile file path
    # --- Gaussian box jitter (LiDAR-frame axes, as the paper measured D_t) ---------------
    sigma_scale: float = 1.0            # multiplies σx, σy (variance by sigma_scale²)  [x]
    sigma_x: float | None = None        # σ along LiDAR x at range 0; None: sqrt(D_t σx²)  [m]
    sigma_y: float | None = None        # σ along LiDAR y at range 0; None: sqrt(D_t σy²)  [m]
    sigma_range_k: float = 0.0          # σ(r) = σ0·(1 + k·r) on top of the profile's  [1/m]
    sigma_z: float | None = None        # centre height jitter  [m]
    size_sigma_rel: float | None = None  # l, w, h jitter relative to the true size  [fraction]
    yaw_sigma: float | None = None      # heading jitter  [rad]
    yaw_flip_prob: float | None = None  # probability a box's heading is reported reversed
    # --- detection and score -------------------------------------------------------------
    miss_rate: float = 0.0              # extra miss probability on top of sensor p_det  [0..1]
    score_visibility_slope: float | None = None  # probit shift of the score level per unit
                                        # visible fraction (half hidden: −slope/2)  [probit]
    score_range_slope: float | None = None  # probit shift per metre; None: profile's fit [1/m]
    score_range_ref: float | None = None    # range of zero shift; None: profile's fit  [m]
    # --- ghost tracks: intermittent false sequences where no vehicle is --------------------
    ghost_birth_rate: float | None = None  # new ghost sequences per frame (Poisson)  [1/frame]
    ghost_lifetime: float | None = None  # mean sequence length (min + geometric); None: the
                                        # fitted length histogram  [frames]
    ghost_min_lifetime: int | None = None  # shortest sequence (with ghost_lifetime)  [frames]
    ghost_appear_prob: float | None = None  # a live ghost is reported in a frame  [0..1]
    ghost_speed_max: float = 1.0        # ghost speed ~ U(0, this), random heading  [m/s]
    ghost_score_band: tuple[float, float] | None = None  # levels of the ghost score table
                                        # (older profiles: of the TRUE table)  [0..1]
    ghost_min_gap: float = 4.0          # births closer than this to a vehicle are dropped  [m]
    # --- single-frame clutter --------------------------------------------------------------
    clutter_rate: float | None = None   # false boxes per frame (Poisson mean); None: the
                                        # profile's KITTI false boxes per frame  [1/frame]
    clutter_score_band: tuple[float, float] = (0.0, 1.0)  # levels of the FALSE table  [0..1]
    false_min_range: float = 3.0        # ghosts and clutter are placed beyond this range  [m]
    # --- duplicate boxes near real vehicles -------------------------------------------------
    duplicate_prob: float | None = None  # probability a detection gets a duplicate  [0..1]
    duplicate_offset: float | None = None  # σ of the duplicate's BEV offset  [m]
    duplicate_score_factor: float = 0.6  # older profiles: duplicate level = original × this

    def __post_init__(self):
        need(self.profile in PROFILE_NAMES or str(self.profile).endswith((".yaml", ".yml")),
             "profile", f"one of {'|'.join(PROFILE_NAMES)} or a profile file (.yaml)",
             self.profile)
        for name in ("sigma_scale", "sigma_range_k", "sigma_z", "size_sigma_rel", "yaw_sigma",
                     "ghost_birth_rate", "ghost_speed_max", "ghost_min_gap", "false_min_range",
                     "duplicate_offset", "duplicate_score_factor", "sigma_x", "sigma_y",
                     "clutter_rate", "score_range_ref"):
            v = getattr(self, name)
            need(v is None or v >= 0, name, ">= 0 (or null: the profile's)", v)
        for name in ("yaw_flip_prob", "miss_rate", "ghost_appear_prob", "duplicate_prob"):
            v = getattr(self, name)
            need(v is None or 0 <= v <= 1, name, "a probability in [0, 1]", v)
        if self.ghost_lifetime is not None:
            need(self.ghost_lifetime >= 1, "ghost_lifetime", ">= 1 [frames]",
                 self.ghost_lifetime)
        if self.ghost_min_lifetime is not None:
            top = self.ghost_lifetime if self.ghost_lifetime is not None else \
                LEGACY_DEFAULTS["ghost_lifetime"]
            need(1 <= self.ghost_min_lifetime <= top, "ghost_min_lifetime",
                 f">= 1 and <= ghost_lifetime ({top}) [frames]", self.ghost_min_lifetime)
        for name in ("ghost_score_band", "clutter_score_band"):
            band = getattr(self, name)
            if band is not None:
                lo, hi = band
                need(0 <= lo <= hi <= 1, name, "[lo, hi] with 0 <= lo <= hi <= 1", [lo, hi])
        for name, per_frame in false_boxes_per_frame(self).items():
            what = ("" if name == "clutter_rate" else
                    " (births x ghost_lifetime: the live ghosts of a frame)")
            need(per_frame <= MAX_FALSE_PER_FRAME, name,
                 f"at most {MAX_FALSE_PER_FRAME:,} false boxes a frame{what}, the bound a run "
                 f"holds (sim.sensor.config.MAX_FALSE_PER_FRAME)", getattr(self, name))

    def legacy(self) -> NoiseConfig:
        """The values the older score-histogram profiles use where a field is null."""
        missing = {k: v for k, v in LEGACY_DEFAULTS.items() if getattr(self, k) is None}
        return replace(self, **missing) if missing else self

    def to_dict(self) -> dict:
        return asdict(self)


# what the retired score-histogram profiles (sim/sensor/em) use for a null field (the
# bounds above read ghost_lifetime's for any profile)
LEGACY_DEFAULTS = dict(sigma_z=0.05, size_sigma_rel=0.03, yaw_sigma=0.03, yaw_flip_prob=0.0,
                       score_visibility_slope=1.5, ghost_birth_rate=0.1, ghost_lifetime=12.0,
                       ghost_min_lifetime=4, ghost_appear_prob=0.6, ghost_score_band=(0.0, 0.4),
                       duplicate_prob=0.02, duplicate_offset=0.6)


# ----------------------------------------------------------------------------------------
# loaders

def sensor_from_dict(d: dict | None, where: str, source=None) -> SensorConfig:
    """The scenario's `sensor:` mapping as a SensorConfig (missing fields take defaults).

    With `view: source`, the truth source (its `sensor_view()`) gives fov_deg, fov_centre_deg
    and range_max unless the mapping sets them."""
    cfg = config_from_dict(SensorConfig, d, where, "sensor")
    if cfg.view == "source":
        if not hasattr(source, "sensor_view"):
            name = getattr(source, "name", "this source")
            raise ConfigError(where, "sensor.view", f"own (the {name} source states no view "
                                                    "of its own)", "source")
        given = d or {}
        cfg = config_from_dict(SensorConfig, {**source.sensor_view(), **given}, where, "sensor")
    return cfg
