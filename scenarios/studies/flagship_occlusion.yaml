# Flagship 4 — prolonged occlusion: re-identification rate and drift vs occlusion length.
# scenarios/occlusion_length.yaml hides a parked car behind a van that stops in front of it;
# the stand time `source.actors.1.stops.0.wait` [s] sets the occlusion length (the report
# measures the hidden frames of every setting from the sensor's evaluable mask: about
# 19 + 10·wait frames). RobMOT against the baseline (robmot-no-validity: score threshold +
# max-age), RobMOT without D_t, RobMOT with σ_est_certainty read as a standard deviation
# (robmot-std: drop at P > 16 m² instead of the code's 4 m²), and the oracle (D_t = the true
# jitter variance).
#   robmot study scenarios/studies/flagship_occlusion.yaml --out runs/flagship_occlusion \
#     && robmot report runs/flagship_occlusion --publish reports/prolonged_occlusion
name: flagship_occlusion
description: >
  Prolonged occlusion: a parked car hidden for about 19 to 99 frames by a van stopping in
  front of it; re-identification rate and coasting drift of RobMOT, RobMOT with the std reading
  of σ_est_certainty, RobMOT without D_t, the
  max-age baseline and the oracle, 10 seeds.
scenarios: [occlusion_length]
trackers: [robmot, robmot-std, robmot-no-dt, robmot-no-validity, oracle]
seeds: {count: 10, start: 0}
grid:
  source.actors.1.stops.0.wait: [0, 1, 2, 3, 4, 6, 8]
