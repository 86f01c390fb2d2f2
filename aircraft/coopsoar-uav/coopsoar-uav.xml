<?xml version="1.0"?>
<!--
  coopsoar-uav: a small soaring UAV of our own (3.0 kg, 3.0 m span, 0.477 m^2, aspect ratio 18.9).

  Where the numbers come from (design values, not a measured airframe):
  * Sizing: wing loading 61.7 N/m^2 puts the best-glide lift coefficient (CL* = sqrt(CD0 / k) = 0.81) at about
    11-12 m/s, the speed range of 2.5-4 m span soaring UAVs such as the ALOFT and SBXC-class sailplanes.
  * Drag polar CD = 0.0184 + 0.0281 CL^2: k = 1 / (pi e AR) with a low-Reynolds-number span efficiency e = 0.6,
    CD0 chosen for best L/D = 1 / (2 sqrt(CD0 k)) = 22 (target 18-25). The polar that JSBSim actually flies is
    measured by `soar polar coopsoar-uav` into polar.toml beside this file.
  * Lift curve 5.7 /rad (2 pi AR / (AR + 2)), CL0 = 0.3 (cambered section), stall near 12 deg alpha.
  * Longitudinal: Cm_alpha = -0.9 (static margin ~16 %), Cm_q = -14, Cm_alphadot = -5: a damped phugoid.
  * Lateral-directional: Cl_beta = -0.12 (polyhedral), Cn_beta = 0.06, Cn_r = -0.08, Cl_r = 0.12, so that
    Cl_beta Cn_r - Cn_beta Cl_r = 0.0024 > 0: spiral stable.
  * Roll: Cl_da = 0.20 /rad with +-20 deg ailerons and Cl_p = -0.5 give a steady roll rate
    p = -(Cl_da da / Cl_p) 2V/b of about 60 deg/s at 12 m/s (>= 40 deg/s for path following).
  * Inertia from a 1.8 kg wing spread over the span and a 1.2 kg fuselage pod: Ixx 0.25, Iyy 0.09, Izz 0.32 kg m^2.
  Controls: fcs/elevator-cmd-norm (+ = nose down), fcs/aileron-cmd-norm (+ = roll right), fcs/rudder-cmd-norm,
  each mapped to +-0.35 rad of surface.
-->
<fdm_config name="coopsoar-uav" version="2.0" release="ALPHA">
  <fileheader>
    <author>coopsoar</author>
    <filecreationdate>2026-12-13</filecreationdate>
    <description>Small soaring UAV for the coopsoar harness</description>
  </fileheader>
  <metrics>
    <wingarea unit="M2">0.477</wingarea>
    <wingspan unit="M">3.0</wingspan>
    <chord unit="M">0.159</chord>
    <htailarea unit="M2">0.06</htailarea>
    <htailarm unit="M">0.75</htailarm>
    <vtailarea unit="M2">0.035</vtailarea>
    <vtailarm unit="M">0.75</vtailarm>
    <location name="AERORP" unit="M"><x>0.35</x><y>0</y><z>0</z></location>
    <location name="EYEPOINT" unit="M"><x>0.10</x><y>0</y><z>0.02</z></location>
    <location name="VRP" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </metrics>
  <mass_balance>
    <ixx unit="KG*M2">0.25</ixx>
    <iyy unit="KG*M2">0.09</iyy>
    <izz unit="KG*M2">0.32</izz>
    <emptywt unit="KG">3.0</emptywt>
    <location name="CG" unit="M"><x>0.35</x><y>0</y><z>0</z></location>
  </mass_balance>
  <!-- No ground contacts: a flight ends 2 m above ground (sim.flight.FlightConfig.floor_m, landed_out),
       before any contact could touch, and JSBSim works out every contact's height above the terrain at every
       step, flying or not: 4 contacts were 18 % of the instructions of a bare step (callgrind, with them and without).
       The empty element stays: without one, JSBSim refuses to load the model. -->
  <ground_reactions/>
  <propulsion/>
  <system file="path-following"/>   <!-- aircraft/systems/path-following.xml: the lateral guidance law -->
  <system file="inner-loops"/>      <!-- aircraft/systems/inner-loops.xml: the autopilot's inner loops -->
  <flight_control name="FCS: coopsoar-uav">
    <channel name="Pitch">
      <summer name="fcs/pitch-trim-sum">
        <input>fcs/elevator-cmd-norm</input>
        <input>fcs/pitch-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <aerosurface_scale name="fcs/elevator-control">
        <input>fcs/pitch-trim-sum</input>
        <range><min>-0.35</min><max>0.35</max></range>
        <output>fcs/elevator-pos-rad</output>
      </aerosurface_scale>
    </channel>
    <channel name="Roll">
      <summer name="fcs/roll-trim-sum">
        <input>fcs/aileron-cmd-norm</input>
        <input>fcs/roll-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <aerosurface_scale name="fcs/left-aileron-control">
        <input>fcs/roll-trim-sum</input>
        <range><min>-0.35</min><max>0.35</max></range>
        <output>fcs/left-aileron-pos-rad</output>
      </aerosurface_scale>
      <aerosurface_scale name="fcs/right-aileron-control">
        <input>-fcs/roll-trim-sum</input>
        <range><min>-0.35</min><max>0.35</max></range>
        <output>fcs/right-aileron-pos-rad</output>
      </aerosurface_scale>
    </channel>
    <channel name="Yaw">
      <summer name="fcs/rudder-command-sum">
        <input>fcs/rudder-cmd-norm</input>
        <input>fcs/yaw-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <aerosurface_scale name="fcs/rudder-control">
        <input>fcs/rudder-command-sum</input>
        <range><min>-0.35</min><max>0.35</max></range>
        <output>fcs/rudder-pos-rad</output>
      </aerosurface_scale>
    </channel>
  </flight_control>
  <aerodynamics>
    <axis name="DRAG">
      <function name="aero/coefficient/CD0">
        <description>zero-lift drag, rising past the stall</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <table>
            <independentVar>aero/alpha-rad</independentVar>
            <tableData>
               -1.5700   1.2000
               -0.3000   0.0600
               -0.2000   0.0184
                0.2000   0.0184
                0.3000   0.0600
                1.5700   1.2000
            </tableData>
          </table>
        </product>
      </function>
      <function name="aero/coefficient/CDi">
        <description>lift-dependent drag k CL^2 (k = 1/(pi e AR), e = 0.6)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>aero/cl-squared</property>
          <value>0.0281</value>
        </product>
      </function>
      <function name="aero/coefficient/CDbeta">
        <description>sideslip drag</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <table>
            <independentVar>aero/beta-rad</independentVar>
            <tableData>
               -0.5000   0.1200
                0.0000   0.0000
                0.5000   0.1200
            </tableData>
          </table>
        </product>
      </function>
    </axis>
    <axis name="SIDE">
      <function name="aero/coefficient/CYb">
        <description>side force due to sideslip</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>aero/beta-rad</property>
          <value>-0.35</value>
        </product>
      </function>
      <function name="aero/coefficient/CYdr">
        <description>side force due to rudder</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>fcs/rudder-pos-rad</property>
          <value>0.12</value>
        </product>
      </function>
    </axis>
    <axis name="LIFT">
      <function name="aero/coefficient/CLalpha">
        <description>lift curve: CL0 0.3, 5.7 per rad, stall near 12 deg</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <table>
            <independentVar>aero/alpha-rad</independentVar>
            <tableData>
               -1.5700   0.0000
               -0.2500  -0.8000
               -0.2000  -0.8400
                0.0000   0.3000
                0.1800   1.3260
                0.2200   1.3500
                0.3000   1.0500
                0.6000   0.8500
                1.5700   0.0000
            </tableData>
          </table>
        </product>
      </function>
      <function name="aero/coefficient/CLq">
        <description>lift due to pitch rate</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>aero/ci2vel</property>
          <property>velocities/q-aero-rad_sec</property>
          <value>6.0</value>
        </product>
      </function>
      <function name="aero/coefficient/CLde">
        <description>lift due to elevator</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>fcs/elevator-pos-rad</property>
          <value>0.25</value>
        </product>
      </function>
    </axis>
    <axis name="ROLL">
      <function name="aero/coefficient/Clb">
        <description>dihedral effect (spiral stability)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/beta-rad</property>
          <value>-0.12</value>
        </product>
      </function>
      <function name="aero/coefficient/Clp">
        <description>roll damping</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/p-aero-rad_sec</property>
          <value>-0.5</value>
        </product>
      </function>
      <function name="aero/coefficient/Clr">
        <description>roll due to yaw rate</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>0.12</value>
        </product>
      </function>
      <function name="aero/coefficient/Clda">
        <description>roll control</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>fcs/left-aileron-pos-rad</property>
          <value>0.2</value>
        </product>
      </function>
      <function name="aero/coefficient/Cldr">
        <description>roll due to rudder</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>fcs/rudder-pos-rad</property>
          <value>0.005</value>
        </product>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/coefficient/Cm0">
        <description>zero-alpha pitching moment</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <value>0.05</value>
        </product>
      </function>
      <function name="aero/coefficient/Cmalpha">
        <description>static stability (static margin about 16 %)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/alpha-rad</property>
          <value>-0.9</value>
        </product>
      </function>
      <function name="aero/coefficient/Cmq">
        <description>pitch damping</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/ci2vel</property>
          <property>velocities/q-aero-rad_sec</property>
          <value>-14.0</value>
        </product>
      </function>
      <function name="aero/coefficient/Cmadot">
        <description>pitch damping due to alpha rate</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/ci2vel</property>
          <property>aero/alphadot-rad_sec</property>
          <value>-5.0</value>
        </product>
      </function>
      <function name="aero/coefficient/Cmde">
        <description>elevator power (+ = nose down)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <property>fcs/elevator-pos-rad</property>
          <value>-1.1</value>
        </product>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/coefficient/Cnb">
        <description>weathercock stability</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/beta-rad</property>
          <value>0.06</value>
        </product>
      </function>
      <function name="aero/coefficient/Cnr">
        <description>yaw damping</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>-0.08</value>
        </product>
      </function>
      <function name="aero/coefficient/Cnp">
        <description>yaw due to roll rate (adverse)</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/p-aero-rad_sec</property>
          <value>-0.05</value>
        </product>
      </function>
      <function name="aero/coefficient/Cndr">
        <description>rudder power</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>fcs/rudder-pos-rad</property>
          <value>-0.05</value>
        </product>
      </function>
      <function name="aero/coefficient/Cnda">
        <description>adverse yaw of the ailerons</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <property>fcs/left-aileron-pos-rad</property>
          <value>-0.01</value>
        </product>
      </function>
    </axis>  </aerodynamics>
</fdm_config>
