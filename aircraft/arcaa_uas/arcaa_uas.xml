<?xml version="1.0"?>
<!--
  ARCAA-like small UAS for fdd-harness: an Aerosonde-derived airframe (AeroSim sample
  configuration, 2002) re-powered with two contra-rotating 3 kW electric drives so that it
  trims in level flight from 22 to 57 m/s. Written for fdd-harness; every number and its
  source is listed in README.md beside this file. No <output> block on purpose.
  Sign conventions: positive elevator = trailing edge down (nose-down moment); positive
  aileron = right-wing-down rolling moment (each side's position is given in that roll
  sense, so the effective aileron is their mean); positive rudder = nose-left moment.
-->
<fdm_config name="arcaa_uas" version="2.0" release="BETA">
  <fileheader>
    <author>fdd-harness</author>
    <description>ARCAA-like UAS (Aerosonde-derived, re-powered), with actuator fault hooks</description>
  </fileheader>

  <metrics>
    <wingarea unit="M2">0.55</wingarea>
    <wingspan unit="M">2.8956</wingspan>
    <chord unit="M">0.18994</chord>
    <htailarea unit="M2">0.0</htailarea>
    <htailarm unit="M">0.0</htailarm>
    <vtailarea unit="M2">0.0</vtailarea>
    <vtailarm unit="M">0.0</vtailarm>
    <location name="AERORP" unit="M"><x>0</x><y>0</y><z>0</z></location>
    <location name="EYEPOINT" unit="M"><x>0</x><y>0</y><z>0</z></location>
    <location name="VRP" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </metrics>

  <mass_balance>
    <!-- JSBSim puts the written ixz into its inertia tensor as written, so -0.1204 gives
         Beard and McLain's J with -Jxz off the diagonal (Jxz = 0.1204; checked by a test). -->
    <ixx unit="KG*M2">0.8244</ixx>
    <iyy unit="KG*M2">1.135</iyy>
    <izz unit="KG*M2">1.759</izz>
    <ixz unit="KG*M2">-0.1204</ixz>
    <emptywt unit="KG">13.5</emptywt>
    <location name="CG" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </mass_balance>

  <ground_reactions>
    <!-- Needed by JSBSim even for an in-air start; touching it ends a run as 'ground'. -->
    <contact type="BOGEY" name="NOSE">
      <location unit="M"><x>-0.5</x><y>0</y><z>-0.3</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction>
      <rolling_friction>0.02</rolling_friction>
      <spring_coeff unit="N/M">3000</spring_coeff><damping_coeff unit="N/M/SEC">100</damping_coeff>
      <max_steer unit="DEG">0</max_steer><brake_group>NONE</brake_group><retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="LEFT_MAIN">
      <location unit="M"><x>0.1</x><y>-0.3</y><z>-0.3</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction>
      <rolling_friction>0.02</rolling_friction>
      <spring_coeff unit="N/M">3000</spring_coeff><damping_coeff unit="N/M/SEC">100</damping_coeff>
      <max_steer unit="DEG">0</max_steer><brake_group>NONE</brake_group><retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="RIGHT_MAIN">
      <location unit="M"><x>0.1</x><y>0.3</y><z>-0.3</z></location>
      <static_friction>0.8</static_friction><dynamic_friction>0.5</dynamic_friction>
      <rolling_friction>0.02</rolling_friction>
      <spring_coeff unit="N/M">3000</spring_coeff><damping_coeff unit="N/M/SEC">100</damping_coeff>
      <max_steer unit="DEG">0</max_steer><brake_group>NONE</brake_group><retractable>0</retractable>
    </contact>
  </ground_reactions>

  <propulsion>
    <!-- Two coaxial contra-rotating drives on the thrust line through the CG: their
         propeller torques and gyroscopic moments cancel. -->
    <engine file="motor_3kw">
      <feed>0</feed>
      <thruster file="prop_20in">
        <sense>1</sense>
        <location unit="M"><x>-0.6</x><y>0</y><z>0</z></location>
        <orient unit="DEG"><pitch>0</pitch><roll>0</roll><yaw>0</yaw></orient>
      </thruster>
    </engine>
    <engine file="motor_3kw">
      <feed>0</feed>
      <thruster file="prop_20in">
        <sense>-1</sense>
        <location unit="M"><x>-0.62</x><y>0</y><z>0</z></location>
        <orient unit="DEG"><pitch>0</pitch><roll>0</roll><yaw>0</yaw></orient>
      </thruster>
    </engine>
    <tank type="FUEL">
      <location unit="M"><x>0</x><y>0</y><z>0</z></location>
      <capacity unit="KG">0.001</capacity>
      <contents unit="KG">0.0</contents>
    </tank>
  </propulsion>

  <flight_control name="arcaa_uas_fcs">
    <!-- Fault hooks, per surface side S (left-aileron, right-aileron, elevator, rudder):
         fdd/S/fault-switch   0 healthy, 1 the actuator is driven to fdd/S/fault-pos-rad
                              (lock-in-place, floating) instead of the command
         fdd/S/effectiveness  gain on the aerodynamically effective deflection (1 healthy)
         JSBSim's own fcs/S-actuator/malfunction/* flags exist too (fail_zero, fail_stuck,
         fail_hardover); fdd-harness drives hard-over through the switch instead. -->
    <property value="0">fdd/left-aileron/fault-switch</property>
    <property value="0">fdd/left-aileron/fault-pos-rad</property>
    <property value="1">fdd/left-aileron/effectiveness</property>
    <property value="0">fdd/right-aileron/fault-switch</property>
    <property value="0">fdd/right-aileron/fault-pos-rad</property>
    <property value="1">fdd/right-aileron/effectiveness</property>
    <property value="0">fdd/elevator/fault-switch</property>
    <property value="0">fdd/elevator/fault-pos-rad</property>
    <property value="1">fdd/elevator/effectiveness</property>
    <property value="0">fdd/rudder/fault-switch</property>
    <property value="0">fdd/rudder/fault-pos-rad</property>
    <property value="1">fdd/rudder/effectiveness</property>

    <channel name="aileron">
      <summer name="fcs/aileron-cmd-sum">
        <input>fcs/aileron-cmd-norm</input>
        <input>fcs/roll-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <pure_gain name="fcs/aileron-cmd-rad">
        <input>fcs/aileron-cmd-sum</input>
        <gain>0.261799</gain>
      </pure_gain>
      <switch name="fdd/left-aileron/demand-rad">
        <default value="fcs/aileron-cmd-rad"/>
        <test logic="AND" value="fdd/left-aileron/fault-pos-rad">
          fdd/left-aileron/fault-switch GE 0.5
        </test>
      </switch>
      <actuator name="fcs/left-aileron-actuator">
        <input>fdd/left-aileron/demand-rad</input>
        <lag>50</lag>
        <rate_limit>5.236</rate_limit>
        <clipto><min>-0.261799</min><max>0.261799</max></clipto>
        <output>fcs/left-aileron-pos-rad</output>
      </actuator>
      <fcs_function name="fdd/left-aileron/effective-rad">
        <function><product><property>fcs/left-aileron-pos-rad</property><property>fdd/left-aileron/effectiveness</property></product></function>
      </fcs_function>
      <switch name="fdd/right-aileron/demand-rad">
        <default value="fcs/aileron-cmd-rad"/>
        <test logic="AND" value="fdd/right-aileron/fault-pos-rad">
          fdd/right-aileron/fault-switch GE 0.5
        </test>
      </switch>
      <actuator name="fcs/right-aileron-actuator">
        <input>fdd/right-aileron/demand-rad</input>
        <lag>50</lag>
        <rate_limit>5.236</rate_limit>
        <clipto><min>-0.261799</min><max>0.261799</max></clipto>
        <output>fcs/right-aileron-pos-rad</output>
      </actuator>
      <fcs_function name="fdd/right-aileron/effective-rad">
        <function><product><property>fcs/right-aileron-pos-rad</property><property>fdd/right-aileron/effectiveness</property></product></function>
      </fcs_function>
      <fcs_function name="fdd/aileron-eff-rad">
        <function><product><value>0.5</value><sum><property>fdd/left-aileron/effective-rad</property><property>fdd/right-aileron/effective-rad</property></sum></product></function>
      </fcs_function>
    </channel>

    <channel name="elevator">
      <summer name="fcs/elevator-cmd-sum">
        <input>fcs/elevator-cmd-norm</input>
        <input>fcs/pitch-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <pure_gain name="fcs/elevator-cmd-rad">
        <input>fcs/elevator-cmd-sum</input>
        <gain>0.436332</gain>
      </pure_gain>
      <switch name="fdd/elevator/demand-rad">
        <default value="fcs/elevator-cmd-rad"/>
        <test logic="AND" value="fdd/elevator/fault-pos-rad">
          fdd/elevator/fault-switch GE 0.5
        </test>
      </switch>
      <actuator name="fcs/elevator-actuator">
        <input>fdd/elevator/demand-rad</input>
        <lag>50</lag>
        <rate_limit>5.236</rate_limit>
        <clipto><min>-0.436332</min><max>0.436332</max></clipto>
        <output>fcs/elevator-pos-rad</output>
      </actuator>
      <fcs_function name="fdd/elevator/effective-rad">
        <function><product><property>fcs/elevator-pos-rad</property><property>fdd/elevator/effectiveness</property></product></function>
      </fcs_function>
      <fcs_function name="fdd/elevator-eff-rad">
        <function><property>fdd/elevator/effective-rad</property></function>
      </fcs_function>
    </channel>

    <channel name="rudder">
      <summer name="fcs/rudder-cmd-sum">
        <input>fcs/rudder-cmd-norm</input>
        <input>fcs/yaw-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <pure_gain name="fcs/rudder-cmd-rad">
        <input>fcs/rudder-cmd-sum</input>
        <gain>0.349066</gain>
      </pure_gain>
      <switch name="fdd/rudder/demand-rad">
        <default value="fcs/rudder-cmd-rad"/>
        <test logic="AND" value="fdd/rudder/fault-pos-rad">
          fdd/rudder/fault-switch GE 0.5
        </test>
      </switch>
      <actuator name="fcs/rudder-actuator">
        <input>fdd/rudder/demand-rad</input>
        <lag>50</lag>
        <rate_limit>5.236</rate_limit>
        <clipto><min>-0.349066</min><max>0.349066</max></clipto>
        <output>fcs/rudder-pos-rad</output>
      </actuator>
      <fcs_function name="fdd/rudder/effective-rad">
        <function><product><property>fcs/rudder-pos-rad</property><property>fdd/rudder/effectiveness</property></product></function>
      </fcs_function>
      <fcs_function name="fdd/rudder-eff-rad">
        <function><property>fdd/rudder/effective-rad</property></function>
      </fcs_function>
    </channel>
  </flight_control>

  <aerodynamics>
    <!-- Aerosonde coefficients per radian (AeroSim column, aileron terms in the
         right-roll-positive sense). Lift, drag and side force in wind axes. -->
    <function name="aero/fdd/CL">
      <sum>
        <value>0.23</value>
        <product><value>5.6106</value><property>aero/alpha-rad</property></product>
        <product><value>7.9543</value><property>aero/ci2vel</property><property>velocities/q-aero-rad_sec</property></product>
        <product><value>1.9724</value><property>aero/ci2vel</property><property>aero/alphadot-rad_sec</property></product>
        <product><value>0.13</value><property>fdd/elevator-eff-rad</property></product>
      </sum>
    </function>
    <function name="aero/fdd/CD">
      <sum>
        <value>0.0434</value>
        <!-- induced: (CL - 0.23)^2 / (pi e AR), e = 0.75, AR = b^2/S = 15.245 -->
        <product><value>0.027837</value>
          <pow><difference><property>aero/fdd/CL</property><value>0.23</value></difference><value>2</value></pow>
        </product>
        <product><value>0.0135</value><abs><property>fdd/elevator-eff-rad</property></abs></product>
        <product><value>0.0302</value><abs><property>fdd/aileron-eff-rad</property></abs></product>
        <product><value>0.0303</value><abs><property>fdd/rudder-eff-rad</property></abs></product>
      </sum>
    </function>
    <axis name="DRAG">
      <function name="aero/force/drag">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/fdd/CD</property></product>
      </function>
    </axis>
    <axis name="SIDE">
      <function name="aero/force/side">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property>
          <sum>
            <product><value>-0.83</value><property>aero/beta-rad</property></product>
            <product><value>0.075</value><property>fdd/aileron-eff-rad</property></product>
            <product><value>0.1914</value><property>fdd/rudder-eff-rad</property></product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="LIFT">
      <function name="aero/force/lift">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/fdd/CL</property></product>
      </function>
    </axis>
    <axis name="ROLL">
      <function name="aero/moment/roll">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property>
          <sum>
            <product><value>-0.13</value><property>aero/beta-rad</property></product>
            <product><value>-0.5051</value><property>aero/bi2vel</property><property>velocities/p-aero-rad_sec</property></product>
            <product><value>0.2519</value><property>aero/bi2vel</property><property>velocities/r-aero-rad_sec</property></product>
            <product><value>0.1695</value><property>fdd/aileron-eff-rad</property></product>
            <product><value>0.0024</value><property>fdd/rudder-eff-rad</property></product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/moment/pitch">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/cbarw-ft</property>
          <sum>
            <value>0.135</value>
            <product><value>-2.7397</value><property>aero/alpha-rad</property></product>
            <product><value>-38.2067</value><property>aero/ci2vel</property><property>velocities/q-aero-rad_sec</property></product>
            <product><value>-10.3796</value><property>aero/ci2vel</property><property>aero/alphadot-rad_sec</property></product>
            <product><value>-0.9918</value><property>fdd/elevator-eff-rad</property></product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/moment/yaw">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property>
          <sum>
            <product><value>0.0726</value><property>aero/beta-rad</property></product>
            <product><value>-0.069</value><property>aero/bi2vel</property><property>velocities/p-aero-rad_sec</property></product>
            <product><value>-0.0946</value><property>aero/bi2vel</property><property>velocities/r-aero-rad_sec</property></product>
            <product><value>-0.0108</value><property>fdd/aileron-eff-rad</property></product>
            <product><value>-0.0693</value><property>fdd/rudder-eff-rad</property></product>
          </sum>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
