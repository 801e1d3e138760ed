<?xml version="1.0" encoding="UTF-8"?>
<!-- vehicle types with real dimensions [m]: a mid-size car, a delivery van, a rigid truck, a city bus -->
<additional>
    <vType id="car"   vClass="passenger" length="4.5"  width="1.8"  height="1.5" accel="2.6" decel="4.5" sigma="0.5" minGap="2.5"/>
    <vType id="van"   vClass="delivery"  length="5.5"  width="2.0"  height="2.4" accel="2.0" decel="4.0" sigma="0.5" minGap="2.5"/>
    <vType id="truck" vClass="truck"     length="12.0" width="2.5"  height="3.8" accel="1.2" decel="4.0" sigma="0.5" minGap="3.0"/>
    <vType id="bus"   vClass="bus"       length="12.0" width="2.55" height="3.1" accel="1.2" decel="4.0" sigma="0.5" minGap="3.0"/>
    <!-- drivers without random imperfection, for scripted encounters (the ego, a lead car) -->
    <vType id="ego"    vClass="passenger" length="4.7" width="1.9" height="1.6" accel="2.6" decel="4.5" sigma="0.0" speedDev="0.0" minGap="2.5"/>
    <vType id="steady" vClass="passenger" length="4.5" width="1.8" height="1.5" accel="2.6" decel="4.5" sigma="0.0" speedDev="0.0" minGap="2.5"/>
    <vTypeDistribution id="mix" vTypes="car van truck bus" probabilities="0.70 0.15 0.10 0.05"/>
</additional>
