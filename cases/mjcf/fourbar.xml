<!-- The planar four-bar of cases/fourbar.yaml written in MJCF: crank, coupler and rocker
     hinge about z, drawn straight along x in the reference pose (L1 = 0.2, L2 = 0.5); the
     rocker tip (L3 = 0.4 along its x) is pinned to the ground pivot (L0 = 0.6, 0, 0) by a
     site-to-site connect; gravity along -y (a vertical plane); the keyframe is the file's
     nominal configuration (crank at 90 degrees, the open assembly mode). -->
<mujoco model="four-bar (MJCF)">
  <option gravity="0 -9.81 0"/>
  <worldbody>
    <site name="ground_pivot" pos="0.6 0 0"/>
    <body name="crank">
      <joint name="crank_joint" type="hinge" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.01"/>
      <body name="coupler" pos="0.2 0 0">
        <joint name="coupler_joint" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.01"/>
        <body name="rocker" pos="0.5 0 0">
          <joint name="rocker_joint" type="hinge" axis="0 0 1"/>
          <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.01"/>
          <site name="rocker_tip" pos="0.4 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="pin" site1="rocker_tip" site2="ground_pivot"/>
  </equality>
  <actuator>
    <motor joint="crank_joint"/>
  </actuator>
  <keyframe>
    <key name="nominal" qpos="1.570796 -1.208082 -1.595799"/>
  </keyframe>
</mujoco>
