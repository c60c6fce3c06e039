<!-- divrepro Thrower: the 7-DoF arm holds a ball in its cup and must throw it so that it lands
     on a goal disc on the floor, out of reach (x 1.2-1.7 m from the shoulder). -->
<mujoco model="divrepro_thrower">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" gravity="0 0 -9.81" integrator="implicitfast"/>
  <default>
    <geom contype="1" conaffinity="0" friction="1 0.1 0.1" condim="3"/>
  </default>
  <visual><global offwidth="480" offheight="480"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" pos="0.8 0 -0.4" size="2.5 2 0.1" rgba="0.85 0.85 0.8 1" conaffinity="1"/>
    <include file="arm7_body.xml"/>
    <body name="ball" pos="0.8 0 0.002">
      <freejoint name="ball"/>
      <geom name="ball" type="sphere" size="0.035" mass="0.02" rgba="0.9 0.1 0.1 1" conaffinity="1" friction="1 0.05 0.05"/>
    </body>
    <body name="goal" mocap="true" pos="1.4 0 -0.399">
      <geom name="goal" type="cylinder" size="0.1 0.001" rgba="0.2 0.8 0.2 0.6" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator>
    <include file="arm7_actuators.xml"/>
  </actuator>
</mujoco>
