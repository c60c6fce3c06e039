<!-- divrepro's 7-DoF arm, shared by Thrower and Striker (our own model; gymnasium dropped the
     originals). Joints as a PR2-like right arm: shoulder pan / lift, upper-arm roll, elbow flex,
     forearm roll, wrist flex / roll. The arm is gravity-compensated (gravcomp="1") so that gravity
     acts on the ball only. The hand ends in a shallow cup that holds the ball (Thrower) or hits it
     (Striker); site "tip" is the cup's centre. Included inside <worldbody>. -->
<mujoco>
  <body name="shoulder_pan_link" pos="0 0 0" gravcomp="1">
    <joint name="shoulder_pan" type="hinge" axis="0 0 1" range="-1.7 1.7" damping="1.0" stiffness="2" armature="0.05"/>
    <geom name="base" type="cylinder" fromto="0 0 -0.4 0 0 -0.05" size="0.06" rgba="0.3 0.3 0.35 1" contype="0" conaffinity="0"/>
    <geom name="shoulder" type="sphere" size="0.07" rgba="0.45 0.45 0.5 1" contype="0" conaffinity="0"/>
    <body name="shoulder_lift_link" pos="0 0 0" gravcomp="1">
      <inertial pos="0 0 0" mass="0.1" diaginertia="1e-3 1e-3 1e-3"/>
      <joint name="shoulder_lift" type="hinge" axis="0 1 0" range="-0.6 1.2" damping="1.0" stiffness="2" armature="0.05"/>
      <body name="upper_arm_link" pos="0 0 0" gravcomp="1">
        <joint name="upper_arm_roll" type="hinge" axis="1 0 0" range="-1.5 1.5" damping="0.5" stiffness="1" armature="0.02"/>
        <geom name="upper_arm" type="capsule" fromto="0 0 0 0.4 0 0" size="0.045" rgba="0.6 0.6 0.65 1" density="300"/>
        <body name="forearm_link" pos="0.4 0 0" gravcomp="1">
          <joint name="elbow_flex" type="hinge" axis="0 1 0" range="-2.2 0.2" damping="0.5" stiffness="1" armature="0.02"/>
          <geom name="forearm" type="capsule" fromto="0 0 0 0.3 0 0" size="0.04" rgba="0.6 0.6 0.65 1" density="300"/>
          <body name="forearm_roll_link" pos="0.3 0 0" gravcomp="1">
      <inertial pos="0 0 0" mass="0.1" diaginertia="1e-3 1e-3 1e-3"/>
            <joint name="forearm_roll" type="hinge" axis="1 0 0" range="-1.5 1.5" damping="0.2" stiffness="0.5" armature="0.01"/>
            <body name="wrist_link" pos="0 0 0" gravcomp="1">
              <joint name="wrist_flex" type="hinge" axis="0 1 0" range="-1.2 1.2" damping="0.2" stiffness="0.5" armature="0.01"/>
              <geom name="wrist" type="capsule" fromto="0 0 0 0.04 0 0" size="0.03" rgba="0.5 0.5 0.55 1" density="300"/>
              <body name="hand" pos="0.04 0 0" gravcomp="1">
                <joint name="wrist_roll" type="hinge" axis="1 0 0" range="-1.5 1.5" damping="0.2" stiffness="0.5" armature="0.01"/>
                <geom name="cup_floor" type="box" pos="0.06 0 -0.04" size="0.06 0.06 0.006" rgba="0.8 0.5 0.2 1" density="300"/>
                <geom name="cup_back" type="box" pos="0.0 0 -0.02" size="0.006 0.06 0.02" rgba="0.8 0.5 0.2 1" density="300"/>
                <geom name="cup_front" type="box" pos="0.12 0 -0.02" size="0.006 0.06 0.02" rgba="0.8 0.5 0.2 1" density="300"/>
                <geom name="cup_left" type="box" pos="0.06 0.06 -0.02" size="0.06 0.006 0.02" rgba="0.8 0.5 0.2 1" density="300"/>
                <geom name="cup_right" type="box" pos="0.06 -0.06 -0.02" size="0.06 0.006 0.02" rgba="0.8 0.5 0.2 1" density="300"/>
                <site name="tip" pos="0.06 0 -0.034" size="0.01" rgba="1 0 0 0.5"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujoco>
