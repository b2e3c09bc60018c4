<mujoco model="stable_support_scene">
  <!-- Base scene for stable-support: the vertical plane y = 0 seen from -y. The object, its
       joints and the fingers are added in code (stable_support.envs.model.build_model). -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480" azimuth="90" elevation="0"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="64" height="64" rgb1="0.82 0.84 0.86" rgb2="0.74 0.76 0.79"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.93 0.95 0.98" rgb2="0.78 0.82 0.88" width="64" height="64"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="object" rgba="0.85 0.55 0.25 1" specular="0.3" shininess="0.4"/>
    <material name="finger" rgba="0.15 0.35 0.8 1" specular="0.5" shininess="0.6"/>
    <material name="finger_free" rgba="0.55 0.6 0.7 1" specular="0.3"/>
    <material name="backdrop" rgba="0.80 0.84 0.89 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.3 -0.6 0.6" dir="-0.3 0.6 -0.6" diffuse="0.6 0.6 0.6" castshadow="true"/>
    <light name="fill" pos="-0.4 -0.5 0.3" dir="0.4 0.5 -0.3" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.2" size="1 1 0.01" material="floor" contype="2" conaffinity="0" condim="3"/>
    <geom name="backdrop" type="box" pos="0 0.12 0" size="0.6 0.005 0.5" material="backdrop" contype="0" conaffinity="0" group="1"/>
    <camera name="front" pos="0 -0.4 -0.01" xyaxes="1 0 0 0 0 1" fovy="40"/>
  </worldbody>
</mujoco>
