<?xml version="1.0"?>
<!-- One of the two 3 kW electric motors of the re-powered ARCAA-like UAS (6 kW in all). -->
<electric_engine name="motor_3kw">
  <power unit="WATTS">3000.0</power>
</electric_engine>
