<mujoco model="ball_beam_contact">
  <compiler angle="radian" />
  <option timestep="0.0001" impratio="100" gravity="0 0 -9.8100000000000005" integrator="RK4" cone="elliptic">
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
    <geom name="floor" type="plane" contype="0" conaffinity="0" size="2 2 0.10000000000000001" material="grid" pos="0 0 -0.29999999999999999" />
    <body name="beam">
      <joint name="theta" type="hinge" axis="0 -1 0" />
      <inertial pos="0 0 0.01" mass="0.59999999999999998" diaginertia="0.049940000000000005 0.049940000000000005 0.049940000000000005" />
      <geom name="beam" type="box" condim="3" size="0.5 0.029999999999999999 0.0050000000000000001" friction="1 0.0050000000000000001 0.0001" mass="0" solref="0.001 1" pos="0 0 0.0050000000000000001" rgba="0.69999999999999996 0.59999999999999998 0.40000000000000002 1" />
    </body>
    <body name="ball" pos="0 0 0.025000000000000001">
      <joint name="ball_x" type="slide" axis="1 0 0" />
      <joint name="ball_z" type="slide" axis="0 0 1" />
      <joint name="ball_spin" type="hinge" axis="0 -1 0" />
      <geom name="ball" type="sphere" condim="3" size="0.014999999999999999" friction="1 0.0050000000000000001 0.0001" mass="0" solref="0.001 1" rgba="0.80000000000000004 0.20000000000000001 0.20000000000000001 1" />
      <inertial pos="0 0 0" mass="0.11" diaginertia="1.0000000000000001e-05 1.0000000000000001e-05 1.0000000000000001e-05" />
    </body>
  </worldbody>
  <actuator>
    <motor name="tau_BB" ctrllimited="false" gear="1" joint="theta" />
  </actuator>
</mujoco>
