<?xml version="1.0"?>
<!--
  The lateral guidance law of every coopsoar glider (sim/guidance.py gives its equations), run by JSBSim's own
  flight-control system at every step, ahead of the inner loops, whose bank command it writes.

  Why here: Python's navigation (sensors, the nearest point of the PH route, modes, thermalling) runs at 10 Hz,
  the rate of ArduPlane's navigation task, and costs more than JSBSim's own step; the law that turns its path
  geometry into a bank command is cheap and must run fast (at 20 Hz in Python the tracking moved still-air
  arrivals 8 m), so it runs here, at the physics rate.

  At each navigation tick sim.jsbsim_io.Airframe.follow() writes the path at the nearest point as the sensors
  saw it: its course (math frame, rad from east, counter-clockwise), curvature (1/m, positive left), the signed
  cross-track error (m, positive: left of the path), the GPS velocity's error (measured less true, held until
  the next tick like the GPS fix), the path's own motion (a drifting thermal's centre; zero on a route) and the
  bank limit; it zeroes the displacement since the tick (ap/guide/east-m, north-m). At every step the law moves
  the geometry on by that displacement, relative to the path's motion (cross-track to second order in the
  distance flown, course to first: millimetres within a tick), and computes

      a = V^2 kappa / max(1 - kappa e, 0.2) + K V wrap(chi_path - atan(e / L) - chi),   bank = -atan(a / g)

  limited to +-the bank limit, V and chi the speed and course of the measured velocity relative to the path.
  While ap/guide/engaged is 0 nothing here runs, and the bank command is whatever Python wrote.
-->
<system name="coopsoar path following">
  <property value="0">ap/bank-cmd-rad</property>      <!-- the inner loops' bank command: ours, or Python's -->
  <property value="0">ap/guide/engaged</property>
  <property value="0">ap/guide/course-rad</property>
  <property value="0">ap/guide/tangent-east</property>
  <property value="0">ap/guide/tangent-north</property>
  <property value="0">ap/guide/curvature-per-m</property>
  <property value="0">ap/guide/course-turn-per-m</property>
  <property value="0">ap/guide/cross-track-m</property>
  <property value="0">ap/guide/velocity-error-east-mps</property>
  <property value="0">ap/guide/velocity-error-north-mps</property>
  <property value="0">ap/guide/drift-east-mps</property>
  <property value="0">ap/guide/drift-north-mps</property>
  <property value="0">ap/guide/bank-limit-rad</property>
  <property value="0">ap/guide/east-m</property>
  <property value="0">ap/guide/north-m</property>
  <property value="0">ap/guide/gravity-mps2</property>   <!-- written by Airframe.engage -->
  <property value="0">ap/gain/approach_distance_m</property>
  <property value="0">ap/gain/course_gain_per_s</property>

  <channel name="path following" execute="ap/guide/engaged">
    <!-- the measured ground velocity, relative to the path's own motion -->
    <fcs_function name="ap/guide/v-east-mps">
      <function>
        <difference>
          <sum>
            <product><property>velocities/v-east-fps</property><value>0.3048</value></product>
            <property>ap/guide/velocity-error-east-mps</property>
          </sum>
          <property>ap/guide/drift-east-mps</property>
        </difference>
      </function>
    </fcs_function>
    <fcs_function name="ap/guide/v-north-mps">
      <function>
        <difference>
          <sum>
            <product><property>velocities/v-north-fps</property><value>0.3048</value></product>
            <property>ap/guide/velocity-error-north-mps</property>
          </sum>
          <property>ap/guide/drift-north-mps</property>
        </difference>
      </function>
    </fcs_function>
    <!-- the displacement since the tick: JSBSim has already moved the state on by this step when the flight-control
         system runs, so this step's velocity over one step is added first -->
    <fcs_function name="ap/guide/east-step">
      <function>
        <sum>
          <property>ap/guide/east-m</property>
          <product><property>ap/guide/v-east-mps</property><property>simulation/dt</property></product>
        </sum>
      </function>
      <output>ap/guide/east-m</output>
    </fcs_function>
    <fcs_function name="ap/guide/north-step">
      <function>
        <sum>
          <property>ap/guide/north-m</property>
          <product><property>ap/guide/v-north-mps</property><property>simulation/dt</property></product>
        </sum>
      </function>
      <output>ap/guide/north-m</output>
    </fcs_function>
    <fcs_function name="ap/guide/speed-mps">
      <function>
        <pow>
          <sum>
            <product><property>ap/guide/v-east-mps</property><property>ap/guide/v-east-mps</property></product>
            <product><property>ap/guide/v-north-mps</property><property>ap/guide/v-north-mps</property></product>
          </sum>
          <value>0.5</value>
        </pow>
      </function>
    </fcs_function>
    <!-- the displacement since the tick along the path's tangent there, and the cross-track error now -->
    <fcs_function name="ap/guide/along-m">
      <function>
        <sum>
          <product><property>ap/guide/tangent-east</property><property>ap/guide/east-m</property></product>
          <product><property>ap/guide/tangent-north</property><property>ap/guide/north-m</property></product>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="ap/guide/error-m">
      <function>
        <sum>
          <property>ap/guide/cross-track-m</property>
          <product><property>ap/guide/tangent-east</property><property>ap/guide/north-m</property></product>
          <product>
            <value>-1</value>
            <property>ap/guide/tangent-north</property>
            <property>ap/guide/east-m</property>
          </product>
          <product>
            <value>-0.5</value>
            <property>ap/guide/curvature-per-m</property>
            <property>ap/guide/along-m</property>
            <property>ap/guide/along-m</property>
          </product>
        </sum>
      </function>
    </fcs_function>
    <!-- course to re-join the path (the path's course turned by kappa / (1 - kappa e) per metre along), less the
         course flown, wrapped to [-pi, pi) (the angle before the wrap lies within -3 pi and 3 pi) -->
    <fcs_function name="ap/guide/course-error-rad">
      <function>
        <difference>
          <fmod>
            <sum>
              <difference>
                <sum>
                  <property>ap/guide/course-rad</property>
                  <product><property>ap/guide/course-turn-per-m</property><property>ap/guide/along-m</property></product>
                </sum>
                <atan><quotient><property>ap/guide/error-m</property><property>ap/gain/approach_distance_m</property></quotient></atan>
                <atan2><property>ap/guide/v-north-mps</property><property>ap/guide/v-east-mps</property></atan2>
              </difference>
              <value>9.42477796076938</value>
            </sum>
            <value>6.283185307179586</value>
          </fmod>
          <value>3.141592653589793</value>
        </difference>
      </function>
    </fcs_function>
    <!-- bank = -atan(a / g), a = V (V kappa / max(1 - kappa e, 0.2) + K wrap(...)), within the bank limit -->
    <fcs_function name="ap/guide/bank-rad">
      <function>
        <product>
          <value>-1</value>
          <atan>
            <quotient>
              <product>
                <property>ap/guide/speed-mps</property>
                <sum>
                  <quotient>
                    <product>
                      <property>ap/guide/speed-mps</property>
                      <property>ap/guide/curvature-per-m</property>
                    </product>
                    <max>
                      <value>0.2</value>
                      <difference>
                        <value>1</value>
                        <product><property>ap/guide/curvature-per-m</property><property>ap/guide/error-m</property></product>
                      </difference>
                    </max>
                  </quotient>
                  <product><property>ap/gain/course_gain_per_s</property><property>ap/guide/course-error-rad</property></product>
                </sum>
              </product>
              <property>ap/guide/gravity-mps2</property>
            </quotient>
          </atan>
        </product>
      </function>
      <clipto><min>-ap/guide/bank-limit-rad</min><max>ap/guide/bank-limit-rad</max></clipto>
      <output>ap/bank-cmd-rad</output>
    </fcs_function>
  </channel>
</system>
