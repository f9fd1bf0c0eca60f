<?xml version="1.0"?>
<!--
  Take-off with JSBSim's own controls, then the decoupling autopilot. c172x from the runway (the package's reset00,
  heading 150): engine start, full throttle, rotate at 55 KCAS with the elevator, climb out with the c172x's own
  wing leveler (ap/attitude_hold, its c172ap.xml) and a fixed elevator, untrimmed. At 400 ft above the ground the
  script lets go of JSBSim's autopilot and engages ours in the climb (bumpless); ours climbs at 4 deg, levels off at 800 ft
  above the ground and turns 60 deg left. (The stock c172x elevator actuator's 2.9-deg hysteresis leaves a small
  limit cycle in gamma.)
  Run it:  autopilot fly runs/c172x-takeoff-engage.xml
-->
<runscript name="c172x take-off with JSBSim's controls, then the decoupling autopilot">
  <use aircraft="c172x" initialize="reset00"/>
  <run start="0.0" end="140" dt="0.008333333333333333">
    <event name="Engine start, take-off power">
      <condition>simulation/sim-time-sec ge 0.0</condition>
      <set name="propulsion/set-running" value="-1"/>
      <set name="fcs/mixture-cmd-norm" value="1"/>
      <set name="fcs/throttle-cmd-norm" value="1.0" action="FG_RAMP" tc="2"/>
      <set name="fcs/left-brake-cmd-norm" value="0"/>
      <set name="fcs/right-brake-cmd-norm" value="0"/>
    </event>
    <event name="Rotate">
      <condition>velocities/vc-kts ge 55</condition>
      <set name="fcs/elevator-cmd-norm" value="-0.25" action="FG_RAMP" tc="1"/>
    </event>
    <event name="Climb out on JSBSim's wing leveler">
      <condition>position/h-agl-ft ge 20</condition>
      <set name="ap/attitude_hold" value="1"/>
      <set name="fcs/elevator-cmd-norm" value="0.0" action="FG_RAMP" tc="3"/>
    </event>
    <event name="Hand over to the decoupling autopilot in the climb">
      <condition>
        position/h-agl-ft ge 250
        velocities/vc-kts ge 60
        flight-path/gamma-deg ge 0
        flight-path/gamma-deg le 10
      </condition>
      <set name="ap/attitude_hold" value="0"/>
      <set name="ap/decoupling/engage" value="1"/>
      <notify>
        <property>velocities/vc-kts</property>
        <property>flight-path/gamma-deg</property>
        <property>attitude/phi-deg</property>
      </notify>
    </event>
    <event name="Climb at 4 deg">
      <condition>ap/decoupling/active == 1</condition>
      <set name="ap/decoupling/gamma-rate-deg_sec" value="0.5"/>
      <set name="ap/decoupling/gamma-cmd-deg" value="4"/>
    </event>
    <event name="Level off at 800 ft above the ground">
      <condition>position/h-agl-ft ge 800</condition>
      <set name="ap/decoupling/gamma-cmd-deg" value="0"/>
    </event>
    <event name="Turn 60 deg left">
      <condition>
        position/h-agl-ft ge 800
        flight-path/gamma-deg le 0.3
      </condition>
      <set name="ap/decoupling/psi-rate-deg_sec" value="3"/>
      <set name="ap/decoupling/psi-cmd-deg" value="90"/>
    </event>
  </run>
</runscript>
