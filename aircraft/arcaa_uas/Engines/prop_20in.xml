<?xml version="1.0"?>
<!-- 0.5 m fixed-pitch propeller (pitch/diameter about 1.0), written for fdd-harness.
     C_THRUST and C_POWER against advance ratio J = V / (n D); propulsive efficiency
     J CT / CP stays at or below 0.80. See ../README.md. -->
<propeller name="prop_20in">
  <ixx unit="KG*M2">0.02</ixx>
  <diameter unit="M">0.5</diameter>
  <numblades>2</numblades>
  <gearratio>1.0</gearratio>
  <table name="C_THRUST" type="internal">
    <tableData>
      0.0   0.110
      0.2   0.105
      0.4   0.095
      0.6   0.080
      0.8   0.060
      1.0   0.035
      1.2   0.008
      1.4  -0.020
      1.6  -0.050
    </tableData>
  </table>
  <table name="C_POWER" type="internal">
    <tableData>
      0.0   0.060
      0.2   0.060
      0.4   0.060
      0.6   0.062
      0.8   0.060
      1.0   0.048
      1.2   0.025
      1.4   0.000
      1.6  -0.030
    </tableData>
  </table>
</propeller>
