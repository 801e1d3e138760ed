<?xml version="1.0" encoding="UTF-8"?>
<!-- one signalised 4-way junction at the origin; world metres, x east, y north -->
<nodes>
    <node id="c" x="0.0"    y="0.0"    type="traffic_light"/>
    <node id="w" x="-250.0" y="0.0"    type="priority"/>
    <node id="e" x="400.0"  y="0.0"    type="priority"/>
    <node id="n" x="0.0"    y="250.0"  type="priority"/>
    <node id="s" x="0.0"    y="-250.0" type="priority"/>
</nodes>
