<?xml version="1.0" encoding="UTF-8"?>
<!-- corner buildings 12 m back from the road centre lines; they hide cross traffic until it is near the junction -->
<additional>
    <poly id="b_ne" type="building" color="150,120,90" fill="1" layer="2" shape="12,12 70,12 70,60 12,60"/>
    <poly id="b_nw" type="building" color="150,120,90" fill="1" layer="2" shape="-70,12 -12,12 -12,60 -70,60"/>
    <poly id="b_sw" type="building" color="150,120,90" fill="1" layer="2" shape="-70,-60 -12,-60 -12,-12 -70,-12"/>
    <poly id="b_se" type="building" color="150,120,90" fill="1" layer="2" shape="12,-60 70,-60 70,-12 12,-12"/>
    <poly id="b_nw2" type="building" color="150,120,90" fill="1" layer="2" shape="-140,14 -85,14 -85,45 -140,45"/>
    <poly id="b_sw2" type="building" color="150,120,90" fill="1" layer="2" shape="-140,-45 -85,-45 -85,-14 -140,-14"/>
</additional>
