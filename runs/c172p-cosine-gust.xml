<?xml version="1.0"?>
<!--
  c172p at 4000 ft / 100 KCAS (JSBSim's trim), the decoupling autopilot engaged and holding gamma and track while
  JSBSim's cosine gust (atmosphere/cosine-gust/*, as in the package's c172_cruise_8K.xml) hits it: 15 ft/s from the
  side (wind frame), 3 s up, 2 s steady, 3 s down; then a 45-deg right turn through the gust's aftermath.
  Run it:  autopilot fly runs/c172p-cosine-gust.xml
-->
<runscript name="c172p: decoupling autopilot in a cosine gust">
  <use aircraft="c172p" initialize="reset01"/>
  <run start="0.0" end="60" dt="0.008333333333333333">
    <property value="4000"> ic/h-sl-ft </property>
    <property value="100"> ic/vc-kts </property>
    <property value="0"> ic/gamma-deg </property>
    <event name="Engine start and trim">
      <condition>simulation/sim-time-sec ge 0.0</condition>
      <set name="propulsion/set-running" value="-1"/>
      <set name="fcs/mixture-cmd-norm" value="1"/>
    </event>
    <event name="Trim">
      <condition>simulation/sim-time-sec ge 0.1</condition>
      <set name="simulation/do_simple_trim" value="1"/>
    </event>
    <event name="Engage">
      <condition>simulation/sim-time-sec ge 1.0</condition>
      <set name="ap/decoupling/engage" value="1"/>
    </event>
    <event name="Cosine gust">
      <condition>simulation/sim-time-sec ge 10.0</condition>
      <set name="atmosphere/cosine-gust/startup-duration-sec" value="3"/>
      <set name="atmosphere/cosine-gust/steady-duration-sec" value="2"/>
      <set name="atmosphere/cosine-gust/end-duration-sec" value="3"/>
      <set name="atmosphere/cosine-gust/magnitude-ft_sec" value="15"/>
      <set name="atmosphere/cosine-gust/frame" value="2"/>
      <set name="atmosphere/cosine-gust/X-velocity-ft_sec" value="0"/>
      <set name="atmosphere/cosine-gust/Y-velocity-ft_sec" value="1"/>
      <set name="atmosphere/cosine-gust/Z-velocity-ft_sec" value="0"/>
      <set name="atmosphere/cosine-gust/start" value="1"/>
    </event>
    <event name="Turn 45 deg right">
      <condition>simulation/sim-time-sec ge 30.0</condition>
      <set name="ap/decoupling/psi-rate-deg_sec" value="3"/>
      <set name="ap/decoupling/psi-cmd-deg" value="195"/>
    </event>
  </run>
</runscript>
