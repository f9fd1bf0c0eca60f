<?xml version="1.0"?>
<!--
  c172p from the package's reset01 (2000 ft, 90 KCAS, climbing at 3 deg), trimmed by JSBSim, then the decoupling
  autopilot engaged through its properties: it holds the climb, levels off (gamma 3 -> 0 deg at 0.5 deg/s) and turns
  90 deg right (ground track 150 -> 240 deg at 5.945 deg/s, about 30 deg of bank), then holds.
  Run it:  autopilot fly runs/c172p-reset01-leveloff-turn.xml
-->
<runscript name="c172p reset01: trim, engage the decoupling autopilot, level off, turn 90 deg">
  <use aircraft="c172p" initialize="reset01"/>
  <run start="0.0" end="60" dt="0.008333333333333333">
    <event name="Engine start">
      <condition>simulation/sim-time-sec ge 0.0</condition>
      <set name="propulsion/set-running" value="-1"/>
      <set name="fcs/mixture-cmd-norm" value="1"/>
    </event>
    <event name="Trim">
      <condition>simulation/sim-time-sec ge 0.1</condition>
      <set name="simulation/do_simple_trim" value="1"/>
    </event>
    <event name="Engage the decoupling autopilot">
      <condition>simulation/sim-time-sec ge 2.0</condition>
      <set name="ap/decoupling/engage" value="1"/>
      <notify>
        <property>ap/decoupling/active</property>
        <property>ap/decoupling/status</property>
        <property>flight-path/gamma-deg</property>
      </notify>
    </event>
    <event name="Level off">
      <condition>simulation/sim-time-sec ge 8.0</condition>
      <set name="ap/decoupling/gamma-rate-deg_sec" value="0.5"/>
      <set name="ap/decoupling/gamma-cmd-deg" value="0"/>
    </event>
    <event name="Turn 90 deg right">
      <condition>simulation/sim-time-sec ge 20.0</condition>
      <set name="ap/decoupling/psi-rate-deg_sec" value="5.945"/>
      <set name="ap/decoupling/psi-cmd-deg" value="240"/>
    </event>
  </run>
</runscript>
