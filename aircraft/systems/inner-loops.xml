<?xml version="1.0"?>
<!--
  The inner loops of every coopsoar glider, run by JSBSim's own flight-control system at every step: bank hold
  (aileron), sideslip damper (rudder) and airspeed hold by pitch (airspeed error -> pitch command, a slow PI
  around the trimmed pitch -> elevator, PD on pitch). A glider has no throttle. Elevator straight from airspeed
  error (one loop) excited the phugoid until it diverged after an updraft step; the cascade damps it.

  Why here and not in Python: the loops run at the physics rate (120 Hz) and cost more in Python than JSBSim's
  own step; here they cost a fraction of it, and only their commands come from outside (the bank from the guidance
  law, path-following.xml, at every step; the airspeed from Python's navigation, at 10 Hz).

  sim.jsbsim_io.Airframe.engage() writes the gains (ap/gain/*, from aircraft/NAME/params.toml, the names of
  sim.params.InnerGains), the trim (elevator command, pitch) and sets ap/engaged; Airframe.command() writes the
  bank and airspeed commands. The bank command is declared in path-following.xml, which every aircraft loads
  first and whose guidance law, when engaged, writes it at every step. While ap/engaged is 0 (trim, open-loop
  tests) nothing here runs, and the surface commands are whatever Python wrote.

  Each integrator adds to its own last output, which its <clipto> has already held within +-its limit
  (anti-windup). The arithmetic is that of the Python loops it replaces, in the same order. Signs (JSBSim):
  +elevator = nose down, +aileron = roll right, -rudder opposes +sideslip.
-->
<system name="coopsoar inner loops">
  <property value="0">ap/engaged</property>
  <property value="0">ap/airspeed-cmd-mps</property>
  <property value="0">ap/elevator-trim</property>
  <property value="0">ap/pitch-trim-rad</property>
  <property value="0">ap/gain/bank_kp_per_rad</property>
  <property value="0">ap/gain/bank_ki_per_rad_s</property>
  <property value="0">ap/gain/bank_kd_per_rad_s</property>
  <property value="0">ap/gain/bank_integral_limit</property>
  <property value="0">ap/gain/slip_kp_per_rad</property>
  <property value="0">ap/gain/slip_ki_per_rad_s</property>
  <property value="0">ap/gain/aileron_rudder_mix</property>
  <property value="0">ap/gain/speed_kp_rad_per_mps</property>
  <property value="0">ap/gain/speed_ki_rad_per_m</property>
  <property value="0">ap/gain/pitch_kp_per_rad</property>
  <property value="0">ap/gain/pitch_kd_per_rad_s</property>

  <channel name="bank hold" execute="ap/engaged">
    <fcs_function name="ap/bank-error-rad">
      <function><difference><property>ap/bank-cmd-rad</property><property>attitude/phi-rad</property></difference></function>
    </fcs_function>
    <fcs_function name="ap/bank-integral">
      <function>
        <sum>
          <property>ap/bank-integral</property>
          <product><property>ap/gain/bank_ki_per_rad_s</property><property>ap/bank-error-rad</property><property>simulation/dt</property></product>
        </sum>
      </function>
      <clipto><min>-ap/gain/bank_integral_limit</min><max>ap/gain/bank_integral_limit</max></clipto>
    </fcs_function>
    <fcs_function name="ap/aileron">
      <function>
        <difference>
          <sum>
            <product><property>ap/gain/bank_kp_per_rad</property><property>ap/bank-error-rad</property></product>
            <property>ap/bank-integral</property>
          </sum>
          <product><property>ap/gain/bank_kd_per_rad_s</property><property>velocities/p-rad_sec</property></product>
        </difference>
      </function>
      <clipto><min>-1</min><max>1</max></clipto>
      <output>fcs/aileron-cmd-norm</output>
    </fcs_function>
  </channel>

  <channel name="sideslip damper" execute="ap/engaged">
    <fcs_function name="ap/slip-integral">
      <function>
        <sum>
          <property>ap/slip-integral</property>
          <product><property>ap/gain/slip_ki_per_rad_s</property><property>aero/beta-rad</property><property>simulation/dt</property></product>
        </sum>
      </function>
      <clipto><min>-1</min><max>1</max></clipto>
    </fcs_function>
    <fcs_function name="ap/rudder">
      <function>
        <sum>
          <product>
            <value>-1</value>
            <sum>
              <product><property>ap/gain/slip_kp_per_rad</property><property>aero/beta-rad</property></product>
              <property>ap/slip-integral</property>
            </sum>
          </product>
          <product><property>ap/gain/aileron_rudder_mix</property><property>ap/aileron</property></product>
        </sum>
      </function>
      <clipto><min>-1</min><max>1</max></clipto>
      <output>fcs/rudder-cmd-norm</output>
    </fcs_function>
  </channel>

  <channel name="airspeed by pitch" execute="ap/engaged">
    <fcs_function name="ap/airspeed-error-mps">
      <function>
        <difference>
          <property>ap/airspeed-cmd-mps</property>
          <product><property>velocities/vtrue-fps</property><value>0.3048</value></product>
        </difference>
      </function>
    </fcs_function>
    <fcs_function name="ap/speed-integral">
      <function>
        <sum>
          <property>ap/speed-integral</property>
          <product><property>ap/gain/speed_ki_rad_per_m</property><property>ap/airspeed-error-mps</property><property>simulation/dt</property></product>
        </sum>
      </function>
      <clipto><min>-0.3</min><max>0.3</max></clipto>
    </fcs_function>
    <!-- too slow -> lower the pitch command -->
    <fcs_function name="ap/pitch-cmd-rad">
      <function>
        <difference>
          <property>ap/pitch-trim-rad</property>
          <sum>
            <product><property>ap/gain/speed_kp_rad_per_mps</property><property>ap/airspeed-error-mps</property></product>
            <property>ap/speed-integral</property>
          </sum>
        </difference>
      </function>
    </fcs_function>
    <!-- nose above the command or rising -> push (+elevator) -->
    <fcs_function name="ap/elevator">
      <function>
        <sum>
          <property>ap/elevator-trim</property>
          <sum>
            <product>
              <property>ap/gain/pitch_kp_per_rad</property>
              <difference><property>attitude/theta-rad</property><property>ap/pitch-cmd-rad</property></difference>
            </product>
            <product><property>ap/gain/pitch_kd_per_rad_s</property><property>velocities/thetadot-rad_sec</property></product>
          </sum>
        </sum>
      </function>
      <clipto><min>-1</min><max>1</max></clipto>
      <output>fcs/elevator-cmd-norm</output>
    </fcs_function>
  </channel>
</system>
