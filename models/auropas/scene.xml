<mujoco model="auropas scene">
  <!-- AuRoPaS (thesis §5.3.1): the robot platform with its global eye, two PTZ rigs 2 m
       outside the search space at 2.5 m, six e-puck evaders. For opening in the viewer
       (python -m mujoco.viewer --mjcf models/auropas/scene.xml); the bed composes the
       same scene with dm_control.mjcf and writes each rig's own Table 5.1 numbers into
       it. README.md beside this file gives the sources. -->
  <include file="../platform/platform.xml"/>

  <asset>
    <model name="ptz_camera" file="../ptz_camera/ptz_camera.xml"/>
    <model name="epuck" file="../epuck/epuck.xml"/>
  </asset>

  <worldbody>
    <!-- The rigs' places: rcsim/config/auropas.py CAM1, CAM2 (a test keeps them equal). -->
    <body name="cam1_mount" pos="-3.2 0 0">
      <attach model="ptz_camera" body="base" prefix="cam1/"/>
    </body>
    <body name="cam2_mount" pos="0 -2.875 0" euler="0 0 1.5707963">
      <attach model="ptz_camera" body="base" prefix="cam2/"/>
    </body>
    <!-- Evaders at the way-points' corners of the search space. -->
    <frame name="epuck0_start" pos="-0.8 0.55 0">
      <attach model="epuck" body="chassis" prefix="epuck0/"/>
    </frame>
    <frame name="epuck1_start" pos="0.8 -0.55 0">
      <attach model="epuck" body="chassis" prefix="epuck1/"/>
    </frame>
    <frame name="epuck2_start" pos="0 0 0">
      <attach model="epuck" body="chassis" prefix="epuck2/"/>
    </frame>
    <frame name="epuck3_start" pos="0.8 0.55 0">
      <attach model="epuck" body="chassis" prefix="epuck3/"/>
    </frame>
    <frame name="epuck4_start" pos="-0.8 -0.55 0">
      <attach model="epuck" body="chassis" prefix="epuck4/"/>
    </frame>
    <frame name="epuck5_start" pos="-0.2 0.6 0">
      <attach model="epuck" body="chassis" prefix="epuck5/"/>
    </frame>
  </worldbody>
</mujoco>
