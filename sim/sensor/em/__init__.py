"""RETIRED: the first testbed's detector model, the "-em" profiles (casa-em, pointrcnn-em,
pvrcnn-em, virconv-em, second-em). Kept only so a scenario that names one still runs as it did;
nothing in the live model (sim/sensor) depends on it, and it is imported only when an "-em"
profile is named (sim.sensor.profiles).

Why retired: its score model was fitted to the *unlabelled* score histograms of the KITTI
detection files by a two-Gaussian EM mixture (`profiles.py`, `benchmarks/fit_score_profiles.py`
re-derives the constants). That matches the mixture of true and false boxes but not either
part (CasA's true positives came out at q10 / q50 = -2.0 / 2.8 where the real ones are
1.2 / 5.0), its detection probability is a logistic in range and visible fraction (the
sensor's `p_*` fields), and its noise fields take fixed values (sim.sensor.config.
LEGACY_DEFAULTS). The labelled fits (sim/sensor/fitted.py, `robmot fit-profile`, data/profiles)
replaced it: no scenario, study or report uses an "-em" profile.

    profiles.py   DetectorProfile, the fitted constants (LEGACY_PROFILES), the EM fit
    scores.py     the logistic detection probability and the native-scale true scores
    noise.py      jitter, duplicates, ghosts and clutter layers (and their numba kernels)
    detector.py   EmDetector: stages 2-7 of sim.sensor.SensorModel.observe for such a profile
"""
