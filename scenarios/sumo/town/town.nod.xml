<?xml version="1.0" encoding="UTF-8"?>
<!-- town grid: 5 x 3 junctions, 70 m blocks; world metres, x east, y north -->
<nodes>
    <node id="n00" x="0.0" y="0.0" type="priority"/>
    <node id="n01" x="0.0" y="70.0" type="priority"/>
    <node id="n02" x="0.0" y="140.0" type="priority"/>
    <node id="n10" x="70.0" y="0.0" type="priority"/>
    <node id="n11" x="70.0" y="70.0" type="priority"/>
    <node id="n12" x="70.0" y="140.0" type="priority"/>
    <node id="n20" x="140.0" y="0.0" type="priority"/>
    <node id="n21" x="140.0" y="70.0" type="priority"/>
    <node id="n22" x="140.0" y="140.0" type="priority"/>
    <node id="n30" x="210.0" y="0.0" type="priority"/>
    <node id="n31" x="210.0" y="70.0" type="priority"/>
    <node id="n32" x="210.0" y="140.0" type="priority"/>
    <node id="n40" x="280.0" y="0.0" type="priority"/>
    <node id="n41" x="280.0" y="70.0" type="priority"/>
    <node id="n42" x="280.0" y="140.0" type="priority"/>
</nodes>
