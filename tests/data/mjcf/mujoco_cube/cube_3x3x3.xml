<!-- Changed from model/cube/cube_3x3x3.xml of the MuJoCo repository (Apache-2.0, LICENSE beside it): its
     meshes, textures and materials removed and each cubelet's compiled inertial written, by
     scripts/strip_mjcf.py (tests/data/mjcf/README.md). -->
<mujoco model="Cube 3x3x3">
  <compiler autolimits="true" />
  <option timestep="0.01" integrator="implicitfast" />
  <size memory="600K" />
  <visual>
    <global azimuth="180" elevation="-20" />
    <headlight ambient="0.3 0.3 0.3" diffuse="0.6 0.6 0.6" specular="0 0 0" />
  </visual>
  <statistic meansize="0.0087" extent="0.1" />
  <default>
    <geom mass="0.00253704" />
    <motor ctrlrange="-0.05 0.05" />
    <default class="cubelet">
      <joint type="ball" armature="0.0001" damping="0.0005" frictionloss="0.001" />
      <geom type="mesh" condim="1" euler="0 0 90" />
    </default>
    <default class="core">
      <geom type="sphere" contype="0" conaffinity="0" group="4" size="0.01" />
    </default>
  </default>
  <asset>
    </asset>
  <worldbody>
    <light pos="0 0 1" />
    <body name="core" childclass="cubelet">
      <geom class="core" />
      <body name="pX">
        <inertial mass="0.00253704" pos="0.019 -4.202557843999233e-19 4.6695087155547034e-20" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="pX" type="hinge" axis="1 0 0" />
      </body>
      <body name="nX">
        <inertial mass="0.00253704" pos="-0.019 -4.202557843999233e-19 4.6695087155547034e-20" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nX" type="hinge" axis="-1 0 0" />
      </body>
      <body name="pY">
        <inertial mass="0.00253704" pos="2.3347543577773424e-20 0.019 4.6695087155547034e-20" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="pY" type="hinge" axis="0 1 0" />
      </body>
      <body name="nY">
        <inertial mass="0.00253704" pos="2.3347543577773424e-20 -0.019 4.6695087155547034e-20" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nY" type="hinge" axis="0 -1 0" />
      </body>
      <body name="pZ">
        <inertial mass="0.00253704" pos="2.3347543577773424e-20 -4.202557843999233e-19 0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="pZ" type="hinge" axis="0 0 1" />
      </body>
      <body name="nZ">
        <inertial mass="0.00253704" pos="2.3347543577773424e-20 -4.202557843999233e-19 -0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nZ" type="hinge" axis="0 0 -1" />
      </body>
      <body name="pX_pY">
        <inertial mass="0.00253704" pos="0.019 0.019 4.6695087155547034e-20" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="pX_pY" />
      </body>
      <body name="nY_pX">
        <inertial mass="0.00253704" pos="0.019 -0.019 4.6695087155547034e-20" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nY_pX" />
      </body>
      <body name="pX_pZ">
        <inertial mass="0.00253704" pos="0.019 -4.202557843999233e-19 0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="pX_pZ" />
      </body>
      <body name="nZ_pX">
        <inertial mass="0.00253704" pos="0.019 -4.202557843999233e-19 -0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nZ_pX" />
      </body>
      <body name="nX_pY">
        <inertial mass="0.00253704" pos="-0.019 0.019 4.6695087155547034e-20" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nX_pY" />
      </body>
      <body name="nX_nY">
        <inertial mass="0.00253704" pos="-0.019 -0.019 4.6695087155547034e-20" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nX_nY" />
      </body>
      <body name="nX_pZ">
        <inertial mass="0.00253704" pos="-0.019 -4.202557843999233e-19 0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nX_pZ" />
      </body>
      <body name="nX_nZ">
        <inertial mass="0.00253704" pos="-0.019 -4.202557843999233e-19 -0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nX_nZ" />
      </body>
      <body name="pY_pZ">
        <inertial mass="0.00253704" pos="2.3347543577773424e-20 0.019 0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="pY_pZ" />
      </body>
      <body name="nZ_pY">
        <inertial mass="0.00253704" pos="2.3347543577773424e-20 0.019 -0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nZ_pY" />
      </body>
      <body name="nY_pZ">
        <inertial mass="0.00253704" pos="2.3347543577773424e-20 -0.019 0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nY_pZ" />
      </body>
      <body name="nY_nZ">
        <inertial mass="0.00253704" pos="2.3347543577773424e-20 -0.019 -0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nY_nZ" />
      </body>
      <body name="pX_pY_pZ">
        <inertial mass="0.00253704" pos="0.019 0.019 0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="pX_pY_pZ" />
      </body>
      <body name="nZ_pX_pY">
        <inertial mass="0.00253704" pos="0.019 0.019 -0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nZ_pX_pY" />
      </body>
      <body name="nY_pX_pZ">
        <inertial mass="0.00253704" pos="0.019 -0.019 0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nY_pX_pZ" />
      </body>
      <body name="nY_nZ_pX">
        <inertial mass="0.00253704" pos="0.019 -0.019 -0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nY_nZ_pX" />
      </body>
      <body name="nX_pY_pZ">
        <inertial mass="0.00253704" pos="-0.019 0.019 0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nX_pY_pZ" />
      </body>
      <body name="nX_nZ_pY">
        <inertial mass="0.00253704" pos="-0.019 0.019 -0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nX_nZ_pY" />
      </body>
      <body name="nX_nY_pZ">
        <inertial mass="0.00253704" pos="-0.019 -0.019 0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nX_nY_pZ" />
      </body>
      <body name="nX_nY_nZ">
        <inertial mass="0.00253704" pos="-0.019 -0.019 -0.019" quat="0.7071067811865476 0.0 0.0 0.7071067811865475" diaginertia="1.4718986074688483e-07 1.4718986074688483e-07 1.4718986074688483e-07" />
        <joint name="nX_nY_nZ" />
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="red" joint="pX" />
    <motor name="orange" joint="nX" />
    <motor name="blue" joint="pY" />
    <motor name="green" joint="nY" />
    <motor name="white" joint="pZ" />
    <motor name="yellow" joint="nZ" />
  </actuator>
</mujoco>