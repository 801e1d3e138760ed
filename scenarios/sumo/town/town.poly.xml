<?xml version="1.0" encoding="UTF-8"?>
<!-- buildings: one per block, 6 m back from the street centre lines (3.2 m lane + sidewalk) -->
<additional>
    <poly id="b0" type="building" color="150,120,90" fill="1" layer="2" shape="6,6 64,6 64,64 6,64 6,6"/>
    <poly id="b1" type="building" color="150,120,90" fill="1" layer="2" shape="6,76 64,76 64,134 6,134 6,76"/>
    <poly id="b2" type="building" color="150,120,90" fill="1" layer="2" shape="76,6 134,6 134,64 76,64 76,6"/>
    <poly id="b3" type="building" color="150,120,90" fill="1" layer="2" shape="76,76 134,76 134,134 76,134 76,76"/>
    <poly id="b4" type="building" color="150,120,90" fill="1" layer="2" shape="146,6 204,6 204,64 146,64 146,6"/>
    <poly id="b5" type="building" color="150,120,90" fill="1" layer="2" shape="146,76 204,76 204,134 146,134 146,76"/>
    <poly id="b6" type="building" color="150,120,90" fill="1" layer="2" shape="216,6 274,6 274,64 216,64 216,6"/>
    <poly id="b7" type="building" color="150,120,90" fill="1" layer="2" shape="216,76 274,76 274,134 216,134 216,76"/>
    <poly id="b8" type="building" color="150,120,90" fill="1" layer="2" shape="6,-36 64,-36 64,-9 6,-9 6,-36"/>
    <poly id="b9" type="building" color="150,120,90" fill="1" layer="2" shape="76,-36 134,-36 134,-9 76,-9 76,-36"/>
    <poly id="b10" type="building" color="150,120,90" fill="1" layer="2" shape="146,-36 204,-36 204,-9 146,-9 146,-36"/>
    <poly id="b11" type="building" color="150,120,90" fill="1" layer="2" shape="216,-36 274,-36 274,-9 216,-9 216,-36"/>
</additional>
