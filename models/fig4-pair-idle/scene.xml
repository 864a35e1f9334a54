<!-- Hand-written viewer scene (not generated): fig4-pair-idle.xml with a light, a floor, a sky, camera "front" and keyframe "displaced". -->
<mujoco model="fig4-pair-idle scene">
  <include file="fig4-pair-idle.xml"/>

  <statistic center="0.4 0.4 1.3" extent="5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="-75" elevation="-15"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="floor" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="floor" texture="floor" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" type="directional" pos="0 -2 8" dir="0.2 0.4 -1" diffuse="0.6 0.6 0.6"/>
    <!-- The lab floor, under the shaking table (the model's "ground" box); visual only. -->
    <geom name="floor" type="plane" size="0 0 0.05" pos="0 0 -0.1" material="floor" contype="0" conaffinity="0"/>
    <camera name="front" pos="0.4 -5.5 2.9" xyaxes="1 0 0 0 0.3 1"/>
  </worldbody>

  <keyframe>
    <!-- qpos, in order: base u front_theta1 front_pinion front_theta2 back_theta1 back_pinion back_theta2 [m for slides, rad for hinges].
         The storey 5 cm off its rest, every shaft at the angle its meshes give (theta1 = u / rho1 = 0.05 / 0.32, theta2 = -(R1 / rho2) theta1 = -3.8 theta1; each clutch's pinion with its gearwheel 1),
         all at rest: press play to watch the free vibration. -->
    <key name="displaced" qpos="0 0.05 0.15625 0.15625 -0.59375 0.15625 0.15625 -0.59375"/>
  </keyframe>
</mujoco>
