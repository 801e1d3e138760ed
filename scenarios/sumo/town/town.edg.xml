<?xml version="1.0" encoding="UTF-8"?>
<!-- two-way streets, one lane each way, 30 km/h; east-west streets have priority -->
<edges>
    <edge id="n00n10" from="n00" to="n10" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n10n00" from="n10" to="n00" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n10n20" from="n10" to="n20" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n20n10" from="n20" to="n10" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n20n30" from="n20" to="n30" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n30n20" from="n30" to="n20" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n30n40" from="n30" to="n40" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n40n30" from="n40" to="n30" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n01n11" from="n01" to="n11" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n11n01" from="n11" to="n01" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n11n21" from="n11" to="n21" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n21n11" from="n21" to="n11" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n21n31" from="n21" to="n31" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n31n21" from="n31" to="n21" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n31n41" from="n31" to="n41" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n41n31" from="n41" to="n31" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n02n12" from="n02" to="n12" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n12n02" from="n12" to="n02" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n12n22" from="n12" to="n22" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n22n12" from="n22" to="n12" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n22n32" from="n22" to="n32" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n32n22" from="n32" to="n22" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n32n42" from="n32" to="n42" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n42n32" from="n42" to="n32" numLanes="1" speed="8.33" priority="3"/>
    <edge id="n00n01" from="n00" to="n01" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n01n00" from="n01" to="n00" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n01n02" from="n01" to="n02" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n02n01" from="n02" to="n01" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n10n11" from="n10" to="n11" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n11n10" from="n11" to="n10" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n11n12" from="n11" to="n12" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n12n11" from="n12" to="n11" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n20n21" from="n20" to="n21" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n21n20" from="n21" to="n20" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n21n22" from="n21" to="n22" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n22n21" from="n22" to="n21" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n30n31" from="n30" to="n31" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n31n30" from="n31" to="n30" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n31n32" from="n31" to="n32" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n32n31" from="n32" to="n31" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n40n41" from="n40" to="n41" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n41n40" from="n41" to="n40" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n41n42" from="n41" to="n42" numLanes="1" speed="8.33" priority="2"/>
    <edge id="n42n41" from="n42" to="n41" numLanes="1" speed="8.33" priority="2"/>
</edges>
