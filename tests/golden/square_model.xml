<mujoco model="stable_support_square">
  <!-- Base scene for stable-support: the vertical plane y = 0 seen from -y. The object, its
       joints and the fingers are added in code (stable_support.envs.model.build_model). -->
  <compiler angle="radian"/>

  <option timestep="0.001" integrator="implicitfast"/>

  <visual>
    <global elevation="0"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.74 0.76 0.79" width="64" height="64"/>
    <texture type="skybox" colorspace="auto" name="sky" builtin="gradient" rgb1="0.93 0.95 0.98" rgb2="0.78 0.82 0.88" width="64" height="384"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="object" specular="0.3" shininess="0.4" rgba="0.85 0.55 0.25 1"/>
    <material name="finger" shininess="0.6" rgba="0.15 0.35 0.8 1"/>
    <material name="finger_free" specular="0.3" rgba="0.55 0.6 0.7 1"/>
    <material name="backdrop" rgba="0.8 0.84 0.89 1"/>
    <mesh name="object_prism" vertex="-0.04 -0.01 -0.04 0.04 -0.01 -0.04 0.04 -0.01 0.04 -0.04 -0.01 0.04 -0.04 0.01 -0.04 0.04 0.01 -0.04 0.04 0.01 0.04 -0.04 0.01 0.04"/>
  </asset>

  <worldbody>
    <geom name="floor" size="1 1 0.01" pos="0 0 -0.2" type="plane" contype="2" conaffinity="0" material="floor"/>
    <geom name="backdrop" size="0.6 0.005 0.5" pos="0 0.12 0" type="box" contype="0" conaffinity="0" group="1" material="backdrop"/>
    <camera name="front" quat="0.707107 0.707107 0 0" pos="0 -0.273266 -0.01" fovy="40"/>
    <light name="key" pos="0.3 -0.6 0.6" dir="-0.333333 0.666667 -0.666667" diffuse="0.6 0.6 0.6"/>
    <light name="fill" castshadow="false" pos="-0.4 -0.5 0.3" dir="0.565685 0.707107 -0.424264" diffuse="0.3 0.3 0.3"/>
    <body name="object" simple="false">
      <inertial pos="0 0 0" mass="0.064" diaginertia="3.62667e-05 6.82667e-05 3.62667e-05"/>
      <joint name="object_x" type="slide" damping="0.001" axis="1 0 0"/>
      <joint name="object_z" type="slide" damping="0.001"/>
      <joint name="object_theta" damping="0.001" axis="0 -1 0"/>
      <geom name="object_geom" quat="1 0 0 0" type="mesh" contype="0" conaffinity="6" condim="1" solref="0.002" density="0" material="object" mesh="object_prism"/>
      <site name="object_com" size="0.002" rgba="0.1 0.1 0.1 1"/>
    </body>
    <body name="finger0" pos="0 0 0.5" mocap="true">
      <geom name="finger0_tip" size="0.003" contype="4" conaffinity="0" condim="1" solref="0.002" density="0" material="finger"/>
      <site name="finger0_touch" size="0.0055" rgba="0 0 0 0"/>
    </body>
    <body name="finger1" pos="0 0 0.5" mocap="true">
      <geom name="finger1_tip" size="0.003" contype="4" conaffinity="0" condim="1" solref="0.002" density="0" material="finger"/>
      <site name="finger1_touch" size="0.0055" rgba="0 0 0 0"/>
    </body>
  </worldbody>

  <sensor>
    <touch site="finger0_touch" name="finger0_force"/>
    <touch site="finger1_touch" name="finger1_force"/>
  </sensor>
</mujoco>
