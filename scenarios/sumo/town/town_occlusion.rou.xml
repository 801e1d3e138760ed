<?xml version="1.0" encoding="UTF-8"?>
<!-- town_occlusion: the ego follows a lead car east along the main street (y = 0); the lead
     car turns left (north) at x = 140 and disappears behind the corner building until the
     ego reaches the junction. Parked cars line the south side of the main street.
     Background traffic starts at t = 0; the ego and the lead car depart at t = 20 s (warmup). -->
<routes>
    <route id="r_ego"  edges="n00n10 n10n20 n20n21 n21n22 n22n32 n32n42"/>
    <route id="r_lead" edges="n10n20 n20n21 n21n22 n22n32 n32n42"/>
    <route id="p_a" edges="n00n10"/>
    <route id="p_b" edges="n10n20"/>
    <route id="p_c" edges="n20n30"/>

    <!-- parked along the south kerb of the main street: stops with parking="true" -->
    <vehicle id="park_0" type="car" depart="0" departPos="14" departSpeed="0" route="p_a"><stop lane="n00n10_0" endPos="14" until="100000" parking="true"/></vehicle>
    <vehicle id="park_1" type="car" depart="0" departPos="20" departSpeed="0" route="p_a"><stop lane="n00n10_0" endPos="20" until="100000" parking="true"/></vehicle>
    <vehicle id="park_2" type="van" depart="0" departPos="33" departSpeed="0" route="p_a"><stop lane="n00n10_0" endPos="33" until="100000" parking="true"/></vehicle>
    <vehicle id="park_3" type="car" depart="0" departPos="45" departSpeed="0" route="p_a"><stop lane="n00n10_0" endPos="45" until="100000" parking="true"/></vehicle>
    <vehicle id="park_4" type="car" depart="0" departPos="12" departSpeed="0" route="p_b"><stop lane="n10n20_0" endPos="12" until="100000" parking="true"/></vehicle>
    <vehicle id="park_5" type="car" depart="0" departPos="26" departSpeed="0" route="p_b"><stop lane="n10n20_0" endPos="26" until="100000" parking="true"/></vehicle>
    <vehicle id="park_6" type="van" depart="0" departPos="38" departSpeed="0" route="p_b"><stop lane="n10n20_0" endPos="38" until="100000" parking="true"/></vehicle>
    <vehicle id="park_7" type="car" depart="0" departPos="50" departSpeed="0" route="p_b"><stop lane="n10n20_0" endPos="50" until="100000" parking="true"/></vehicle>
    <vehicle id="park_8" type="car" depart="0" departPos="20" departSpeed="0" route="p_c"><stop lane="n20n30_0" endPos="20" until="100000" parking="true"/></vehicle>
    <vehicle id="park_9" type="car" depart="0" departPos="40" departSpeed="0" route="p_c"><stop lane="n20n30_0" endPos="40" until="100000" parking="true"/></vehicle>

    <!-- background traffic: oncoming on the east end of the main street (never across the lead car's left turn), cross traffic, the northern street -->
    <flow id="f_west"  type="mix" begin="0" end="3600" period="exp(0.10)" from="n40n30" to="n31n32" departSpeed="max"/>
    <flow id="f_north" type="mix" begin="0" end="3600" period="exp(0.05)" from="n02n12" to="n32n42" departSpeed="max"/>
    <flow id="f_south" type="mix" begin="0" end="3600" period="exp(0.05)" from="n42n32" to="n12n02" departSpeed="max"/>
    <flow id="f_x70"   type="mix" begin="0" end="3600" period="exp(0.05)" from="n12n11" to="n11n10" departSpeed="max"/>
    <flow id="f_x210"  type="mix" begin="0" end="3600" period="exp(0.05)" from="n30n31" to="n31n32" departSpeed="max"/>

    <vehicle id="ego"  type="ego" depart="20" departPos="15" departSpeed="max" speedFactor="0.9" route="r_ego"/>
    <vehicle id="lead" type="steady" depart="20" departPos="2"  departSpeed="max" route="r_lead"/>
</routes>
