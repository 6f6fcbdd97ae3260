<mujoco model="ptz_camera">
  <!-- A pan-tilt CCTV camera modelled on the Videotec Ulisse Compact (thesis §5.3.2,
       Table 5.1). Numbers and their sources: README.md beside this file. The rig's base
       frame sits on the ground under the pan axis; the tilt axis is H above the ground. -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="ptz">
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1"/>
      </default>
      <default class="axis">
        <!-- Motor, gearbox and housing reflected to the joint (a guess until identified). -->
        <joint armature="0.05" damping="0.02"/>
      </default>
      <default class="servo">
        <!-- The onboard velocity controller: a velocity servo of finite bandwidth
             (kv / armature ≈ 20 rad/s, a 50 ms time constant) whose torque saturates. -->
        <velocity kv="1.0" forcerange="-2 2" ctrlrange="-1.745 1.745"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="ptz">
      <!-- A mast from the ground to the pan head (the lab's mounting: a guess). -->
      <geom name="mast" class="visual" type="cylinder" size="0.03 1.2" pos="0 0 1.2"/>
      <body name="pan" pos="0 0 2.5">
        <inertial pos="0 0 0" mass="2.0" diaginertia="0.01 0.01 0.01"/>
        <joint name="pan" class="axis" type="hinge" axis="0 0 1"/>
        <geom name="pan_head" class="visual" type="cylinder" size="0.06 0.04" pos="0 0 -0.04"/>
        <!-- The tilt axis: D (Table 5.1) in front of the pan axis, at height H. Positive
             tilt turns the view down (a depression angle; 0 = level). -->
        <body name="tilt" pos="0.124 0 0">
          <inertial pos="0 0 0" mass="1.5" diaginertia="0.008 0.008 0.008"/>
          <joint name="tilt" class="axis" type="hinge" axis="0 1 0" range="-0.1745 1.5708"/>
          <geom name="housing" class="visual" type="box" size="0.11 0.05 0.05" pos="0.05 0 0"/>
          <!-- Optical centre at (x_off, y_off, z_off) of Table 5.1 in the tilt frame, looking
               along the tilt frame's +x, image up = +z. fovy from λ and a 1/4" sensor. -->
          <camera name="view" pos="0.1485 -0.0275 0.02" xyaxes="0 -1 0 0 0 1" fovy="4.627"/>
          <site name="optical_centre" pos="0.1485 -0.0275 0.02" size="0.005" group="4"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="pan" class="servo" joint="pan"/>
    <velocity name="tilt" class="servo" joint="tilt"/>
  </actuator>

  <sensor>
    <jointpos name="pan_angle" joint="pan"/>
    <jointpos name="tilt_angle" joint="tilt"/>
  </sensor>
</mujoco>
