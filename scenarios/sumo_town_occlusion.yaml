name: sumo_town_occlusion
description: >-
  A SUMO town grid (70 m blocks, one lane each way, 30 km/h) with a building on every block
  and cars and vans parked along the south kerb of the main street. The ego follows a lead
  car east along the main street; the lead car turns left at x = 140 m and is hidden behind
  the corner building for about 68 frames (6.8 s) until the ego reaches the junction and sees
  it again some 60 m up the cross street, then it turns out of sight once more. Background
  traffic (cars, vans, trucks, buses) crosses the grid. Stresses prolonged occlusion by
  static structures, re-identification after it, and parked cars next to moving traffic.
seed: 0
duration: 30.0        # [s]
dt: 0.1               # [s]
source:
  name: sumo
  network:
    nodes: sumo/town/town.nod.xml
    edges: sumo/town/town.edg.xml
  routes: [sumo/town/town_occlusion.rou.xml]
  additional: [sumo/town/vtypes.add.xml, sumo/town/town.poly.xml]
  ego: ego
  warmup: 20.0        # [s] background traffic fills the grid; the ego departs at t = 20 s
occluders: []
sensor: {range_max: 80.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
