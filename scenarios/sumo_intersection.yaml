name: sumo_intersection
description: >-
  A signalised 4-way junction (two lanes each way, 50 km/h) with buildings on every corner.
  The ego drives west to east through it, waiting at the light when it is red, while cross
  traffic of cars, vans, trucks and buses runs north-south and turns in front of it. Cross
  traffic is hidden by the corner buildings until it is close to the junction, so tracks are
  born late and at short range; queues of vehicles occlude each other at the stop lines.
seed: 0
duration: 30.0        # [s]
dt: 0.1               # [s]
source:
  name: sumo
  network:
    nodes: sumo/intersection/cross.nod.xml
    edges: sumo/intersection/cross.edg.xml
  routes: [sumo/intersection/cross.rou.xml]
  additional: [sumo/town/vtypes.add.xml, sumo/intersection/cross.poly.xml]
  ego: ego
  warmup: 30.0        # [s] the ego departs at t = 30 s into settled traffic
occluders: []
sensor: {range_max: 80.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
