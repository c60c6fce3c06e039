<!-- divrepro Striker: a ball lies on the table in front of the 7-DoF arm; the arm must strike it
     so that it rolls into a goal disc further away on the table. -->
<mujoco model="divrepro_striker">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" gravity="0 0 -9.81" integrator="implicitfast"/>
  <default>
    <geom contype="1" conaffinity="0" friction="1 0.1 0.1" condim="3"/>
  </default>
  <visual><global offwidth="480" offheight="480"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" diffuse="0.8 0.8 0.8"/>
    <geom name="table" type="plane" pos="0.8 0 -0.4" size="2.5 2 0.1" rgba="0.55 0.7 0.55 1" conaffinity="1"/>
    <include file="arm7_body.xml"/>
    <body name="ball" pos="0.55 -0.2 -0.365">
      <freejoint name="ball"/>
      <geom name="ball" type="sphere" size="0.035" mass="0.02" rgba="0.9 0.9 0.9 1" conaffinity="1" friction="0.5 0.005 0.0001"/>
    </body>
    <body name="goal" mocap="true" pos="1.0 0.3 -0.399">
      <geom name="goal" type="cylinder" size="0.08 0.001" rgba="0.9 0.2 0.2 0.6" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator>
    <include file="arm7_actuators.xml"/>
  </actuator>
</mujoco>
