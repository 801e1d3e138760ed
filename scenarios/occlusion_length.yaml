# occlusion_length — one knob for how long a car is hidden: a parked car at the far kerb is
# hidden by a van that brakes to a stand right in front of it (between it and the ego), waits,
# and drives on (a van, 2 m tall, not a car: with the sensor's height-aware occlusion a LiDAR
# 1.73 m up sees the parked car's roof over a car). The ego waits at a red light across the street, so the geometry is static
# except for the occluder. Its stand time `source.actors.1.stops.0.wait` [s] sets the length
# of the occlusion:
#
#     hidden frames ≈ c + 10 · wait        (dt = 0.1 s)
#
# where c (frames) covers the last metres of braking and the first metres of driving off, while
# the occluder's shadow still covers the parked car. The flagship report measures the hidden frames
# per setting from the sensor's evaluable mask rather than assuming this formula.
# The hidden car is parked: the paper's drift case (a coasting track of a stationary car whose
# noisy boxes taught the filter an illusory velocity, Figs. 1 and 4), here with a controlled
# occlusion length for re-identification and drift.
name: occlusion_length
description: >
  A parked car hidden by a van that stops in front of it for `source.actors.1.stops.0.wait`
  seconds (the occlusion-length knob), seen by a waiting ego before and after. Stresses track
  memory, coasting drift of a stationary car and re-identification versus occlusion length.
seed: 0
duration: 20.0        # [s]
dt: 0.1               # [s]
source:
  name: scripted
  ego: {start: [0.0, 0.0], heading_deg: 0, speed: 0.0}    # waiting at a red light
  actors:
    # the hidden car: parked at the far kerb, 5.7 m to the ego's left
    - {id: 1, kind: parked, start: [0.0, 5.7]}
    # the occluder: a van in the lane between, 3.5 m left of the ego; it drives at 8 m/s,
    # brakes at 4 m/s² from t = 6 s to a stand at x = 0 in front of the car, waits, and
    # drives off at 3 m/s² back to 8 m/s
    - {id: 2, kind: van, start: [-56.0, 3.5], speed: 8.0,
       stops: [{t: 6.0, decel: 4.0, wait: 3.0, accel: 3.0}]}
sensor: {range_max: 80.0, fov_deg: 360.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
