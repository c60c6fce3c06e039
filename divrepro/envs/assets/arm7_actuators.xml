<!-- Torque motors of the 7-DoF arm (arm7_body.xml); actions in [-2, 2] as Pusher's. -->
<mujoco>
  <motor name="shoulder_pan" joint="shoulder_pan" ctrlrange="-2 2" gear="8"/>
  <motor name="shoulder_lift" joint="shoulder_lift" ctrlrange="-2 2" gear="8"/>
  <motor name="upper_arm_roll" joint="upper_arm_roll" ctrlrange="-2 2" gear="3"/>
  <motor name="elbow_flex" joint="elbow_flex" ctrlrange="-2 2" gear="5"/>
  <motor name="forearm_roll" joint="forearm_roll" ctrlrange="-2 2" gear="1"/>
  <motor name="wrist_flex" joint="wrist_flex" ctrlrange="-2 2" gear="1"/>
  <motor name="wrist_roll" joint="wrist_roll" ctrlrange="-2 2" gear="1"/>
</mujoco>
