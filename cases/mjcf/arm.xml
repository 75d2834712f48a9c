<!-- A small MJCF arm for the MJCF reader's tests: a base yaw, a shoulder whose body is
     turned by euler angles (its hinge about the body's y), an elbow whose hinge sits off
     the body origin (jnt_pos), a prismatic wrist along a tilted axis, two hinges in one
     body and a welded tool body (no joint). -->
<mujoco model="mjcf arm">
  <compiler angle="degree"/>
  <worldbody>
    <body name="turret" pos="0 0 0.3">
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom type="cylinder" size="0.05 0.05" mass="2"/>
      <body name="upper" pos="0 0.1 0.05" euler="90 0 0">
        <joint name="shoulder" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.03" mass="1.5"/>
        <body name="fore" pos="0.4 0 0" euler="0 0 20">
          <joint name="elbow" type="hinge" axis="0 0 1" pos="-0.02 0.01 0"/>
          <geom type="capsule" fromto="0 0 0 0.3 0.05 0" size="0.02" mass="1"/>
          <body name="slider" pos="0.3 0 0">
            <joint name="extend" type="slide" axis="0.6 0.8 0"/>
            <geom type="box" size="0.03 0.02 0.01" pos="0.01 0 0.02" mass="0.3"/>
            <body name="wrist" pos="0.05 0 0" quat="0.9 0.1 0.3 0.2">
              <joint name="wrist_1" type="hinge" axis="1 0 0"/>
              <joint name="wrist_2" type="hinge" axis="0 -1 0" pos="0 0 0.02"/>
              <geom type="sphere" size="0.02" pos="0.01 0.01 0" mass="0.2"/>
              <body name="tool" pos="0 0 0.06">
                <geom type="box" size="0.01 0.01 0.03" pos="0 0.01 0.02" mass="0.1"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
