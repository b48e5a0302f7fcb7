<mujoco model="furuta_described">
  <compiler angle="radian" />
  <option timestep="0.001" gravity="0 0 -9.8100000000000005" integrator="RK4">
    <flag autoreset="disable" />
  </option>
  <visual>
    <quality shadowsize="0" offsamples="0" />
    <headlight ambient="0.34999999999999998 0.34999999999999998 0.34999999999999998" diffuse="0.45000000000000001 0.45000000000000001 0.45000000000000001" specular="0.10000000000000001 0.10000000000000001 0.10000000000000001" />
    <rgba haze="0.71999999999999997 0.80000000000000004 0.88 1" />
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.22 0.35999999999999999 0.56000000000000005" rgb2="0.71999999999999997 0.80000000000000004 0.88" width="64" height="384" />
    <texture name="grid" type="2d" builtin="checker" rgb1="0.56000000000000005 0.56000000000000005 0.53000000000000003" rgb2="0.44 0.44 0.41999999999999998" mark="edge" markrgb="0.35999999999999999 0.35999999999999999 0.34000000000000002" width="64" height="64" />
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0" />
  </asset>
  <worldbody>
    <light name="sun" directional="true" castshadow="false" pos="0 -2 4" dir="0.29999999999999999 0.59999999999999998 -1" ambient="0.050000000000000003 0.050000000000000003 0.050000000000000003" diffuse="0.55000000000000004 0.55000000000000004 0.52000000000000002" specular="0.14999999999999999 0.14999999999999999 0.14999999999999999" />
    <body name="arm" pos="0 0 0" xyaxes="1 0 0 -0 1 -0">
      <joint name="phi" type="hinge" axis="0 0 1" armature="0" damping="0" />
      <inertial pos="1 0 0" quat="1 0 0 0" mass="0.44" diaginertia="0.0001 0.0040499999999999998 0.0040499999999999998" />
      <geom name="arm_rod" type="capsule" contype="0" conaffinity="0" size="0.0086" mass="0" fromto="0 0 0 1 0 0" rgba="0.29999999999999999 0.5 0.80000000000000004 1" />
      <geom name="arm_com" type="sphere" contype="0" conaffinity="0" size="0.010750000000000001" mass="0" pos="1 0 0" rgba="0.90000000000000002 0.59999999999999998 0.20000000000000001 1" />
      <body name="pole" pos="1 0 0" xyaxes="6.123233995736766e-17 0 1 -0 1 -0">
        <joint name="theta" type="hinge" axis="-0 -0 1" armature="0" damping="0" />
        <inertial pos="0.215 0 0" quat="1 0 0 0" mass="0.14000000000000001" diaginertia="3.0000000000000004e-05 0.00101 0.0010200000000000001" />
        <geom name="pole_rod" type="capsule" contype="0" conaffinity="0" size="0.0043" mass="0" fromto="0 0 0 0.215 0 0" rgba="0.80000000000000004 0.80000000000000004 0.80000000000000004 1" />
        <geom name="pole_com" type="sphere" contype="0" conaffinity="0" size="0.0172" mass="0" pos="0.215 0 0" rgba="0.80000000000000004 0.20000000000000001 0.20000000000000001 1" />
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau" ctrllimited="false" gear="1" joint="phi" />
  </actuator>
</mujoco>
