<?xml version="1.0" encoding="UTF-8"?>
<!-- two lanes each way, 50 km/h -->
<edges>
    <edge id="wc" from="w" to="c" numLanes="2" speed="13.89"/>
    <edge id="cw" from="c" to="w" numLanes="2" speed="13.89"/>
    <edge id="ec" from="e" to="c" numLanes="2" speed="13.89"/>
    <edge id="ce" from="c" to="e" numLanes="2" speed="13.89"/>
    <edge id="nc" from="n" to="c" numLanes="2" speed="13.89"/>
    <edge id="cn" from="c" to="n" numLanes="2" speed="13.89"/>
    <edge id="sc" from="s" to="c" numLanes="2" speed="13.89"/>
    <edge id="cs" from="c" to="s" numLanes="2" speed="13.89"/>
</edges>
