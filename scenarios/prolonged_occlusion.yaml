# prolonged_occlusion — the paper's Fig. 6 case: a car hidden for about 50 frames and more,
# then visible again. The ego waits at a red light. Car 1 drives along a street behind a
# building block and is hidden by the block for about 6 s, reappearing at ~50 m where the
# detector scores lower. Car 2, in the far lane of a parallel road to the right, catches up
# with a slow truck in the near lane and drives in its shadow for about 6.5 s (a moving
# occluder), reappearing at ~30 m. A tracker must keep both tracks alive (uncertainty-based
# memory, not a fixed max-age) with estimates that do not drift, and re-associate them when
# they reappear.
name: prolonged_occlusion
description: >
  Two cars hidden for 50+ frames each, one behind a building block, one in the shadow of a slow
  truck it catches up with; both are seen before and after. Stresses track memory during
  prolonged occlusion, drift of the coasting estimate, and re-identification on reappearance.
seed: 0
duration: 20.0        # [s]
dt: 0.1               # [s]
source:
  name: scripted
  ego: {start: [0.0, 0.0], heading_deg: 0, speed: 0.0}   # waiting at a red light
  actors:
    - {id: 1, kind: car, start: [-25.0, 30.0], heading_deg: 0, speed: 6.0}     # behind the block
    # the truck's shadow on the far lane is ~1.5x its length and moves at 1.5x its speed
    # (3 m/s): car 2 is seen for ~4 s, fully hidden from about t = 6 s to t = 12.5 s
    - {id: 2, kind: car, start: [-52.0, -13.5], heading_deg: 0, speed: 5.5}    # far lane
    - {id: 3, kind: truck, start: [-20.0, -9.0], heading_deg: 0, speed: 2.0}   # near lane
    - {id: 4, kind: parked, start: [14.0, 4.6], heading_deg: 180}
occluders:
  - {kind: building, polygon: [[0.0, 10.0], [15.0, 10.0], [15.0, 22.0], [0.0, 22.0]]}
sensor: {range_max: 80.0, fov_deg: 360.0}
noise: {profile: pvrcnn}
tracker: {name: robmot, preset: pvrcnn}
