<?xml version="1.0" encoding="UTF-8"?>
<!-- intersection: the ego drives west -> east through the signalised junction while cross
     traffic (cars, vans, trucks, buses) runs north <-> south and turns. Background traffic
     starts at t = 0; the ego departs at t = 30 s (warmup). -->
<routes>
    <route id="r_ego" edges="wc ce"/>
    <flow id="f_ns" type="mix" begin="0" end="3600" period="exp(0.20)" from="nc" to="cs" departLane="best" departSpeed="max"/>
    <flow id="f_sn" type="mix" begin="0" end="3600" period="exp(0.20)" from="sc" to="cn" departLane="best" departSpeed="max"/>
    <flow id="f_nw" type="mix" begin="0" end="3600" period="exp(0.05)" from="nc" to="cw" departLane="best" departSpeed="max"/>
    <flow id="f_se" type="mix" begin="0" end="3600" period="exp(0.05)" from="sc" to="ce" departLane="best" departSpeed="max"/>
    <flow id="f_ew" type="mix" begin="0" end="3600" period="exp(0.12)" from="ec" to="cw" departLane="best" departSpeed="max"/>
    <flow id="f_we" type="mix" begin="0" end="3600" period="exp(0.08)" from="wc" to="ce" departLane="best" departSpeed="max"/>
    <flow id="f_ws" type="mix" begin="0" end="3600" period="exp(0.04)" from="wc" to="cs" departLane="best" departSpeed="max"/>
    <vehicle id="ego" type="ego" depart="30" departPos="60" departLane="1" departSpeed="max" route="r_ego"/>
</routes>
