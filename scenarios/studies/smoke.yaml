# smoke — the smallest study that exercises the whole machinery: a grid (σ scale), two
# trackers, two seeds, a fixed override, on a short prolonged-occlusion scene. 8 runs of 40
# frames; a few seconds end to end. CI and the executor-equality test run it.
name: smoke
description: >
  Plumbing check: RobMOT with and without D_t, at the nominal and a doubled detector σ, two
  seeds, 4 s of prolonged_occlusion.
scenarios: [prolonged_occlusion]
trackers: [robmot, robmot-no-dt]
seeds: {count: 2, start: 0}
grid:
  noise.sigma_scale: [1, 2]
set:
  duration: 4.0        # [s] 40 frames
