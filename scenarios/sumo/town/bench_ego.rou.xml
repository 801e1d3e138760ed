<?xml version="1.0" encoding="UTF-8"?>
<!-- benchmark ego: circles the block x 70..140, y 0..70 for as long as any benchmark runs -->
<routes>
    <route id="r_loop" edges="n10n20 n20n21 n21n11 n11n10" repeat="100"/>
    <vehicle id="loop_ego" type="ego" depart="0" departPos="5" route="r_loop"/>
</routes>
