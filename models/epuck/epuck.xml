<mujoco model="epuck">
  <!-- e-puck (GCtronic / EPFL). Numbers and their sources: README.md beside this file. -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="epuck">
      <geom density="0"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="collision">
        <!-- Collision bits: 1 the ground, 2 robot bodies (robots bump into each other), 4 the
             parts that touch only the ground (wheels, skids). -->
        <geom group="3" contype="2" conaffinity="2"/>
        <default class="wheel">
          <!-- The tyre is a green O-ring (e-puck.org). A sphere of the wheel's radius touches the ground at one point right under the
               axle, as a thin tyre does, at a third of a cylinder's contact cost. -->
          <geom type="sphere" size="0.0205" contype="4" conaffinity="1" friction="1.0 0.005 0.0001"
                solref="0.008 1" solimp="0.99 0.995 0.001" rgba="0.25 0.6 0.3 1"/>
        </default>
        <default class="support">
          <!-- Two plastic skids, 0.5 mm clear of the ground, catch the body when it pitches;
               they slide: condim 1 with priority so the floor's friction does not apply. -->
          <geom type="sphere" size="0.003" condim="1" priority="1" contype="4" conaffinity="1"
                rgba="0.9 0.9 0.9 1"/>
        </default>
      </default>
      <default class="wheel_joint">
        <!-- armature: rotor inertia reflected through the 50:1 gear (a guess until identified). -->
        <joint type="hinge" axis="0 1 0" armature="1e-4" damping="1e-5"/>
      </default>
      <default class="stepper">
        <!-- A stepper holds its commanded step count: an integrated-velocity servo.
             ctrl is the wheel speed in rad/s (1000 steps/s = 2*pi rad/s). -->
        <intvelocity kp="0.5" dampratio="1" ctrlrange="-6.2832 6.2832" actrange="-1e9 1e9" forcerange="-0.02 0.02"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Frame origin: on the ground, midway between the wheel contacts; x forward, z up. -->
    <body name="chassis" childclass="epuck">
      <freejoint name="root"/>
      <inertial pos="0 0 0.025" mass="0.15" diaginertia="1.2e-4 1.2e-4 9.2e-5"/>
      <!-- The shell is clear plastic: from above one sees the grey motors and battery through
           it, and the green main board on top, its rim outside the marker. -->
      <geom name="body" class="collision" type="cylinder" size="0.035 0.025" pos="0 0 0.028" rgba="0.45 0.47 0.45 1"/>
      <geom name="board" class="visual" type="cylinder" size="0.035 0.0005" pos="0 0 0.0527" rgba="0.13 0.40 0.20 1"/>
      <geom name="front_skid" class="support" pos="0.025 0 0.0035"/>
      <geom name="rear_skid" class="support" pos="-0.025 0 0.0035"/>
      <!-- Top marker: blue disc with a black dot towards the front, seen by the global eye. -->
      <geom name="blob" class="visual" type="cylinder" size="0.03 0.0005" pos="0 0 0.0535" rgba="0.05 0.15 0.85 1"/>
      <geom name="dot" class="visual" type="cylinder" size="0.009 0.0005" pos="0.017 0 0.0537" rgba="0.02 0.02 0.02 1"/>
      <site name="marker" pos="0 0 0.0542" size="0.002" group="4"/>
      <body name="left_wheel" pos="0 0.0265 0.0205">
        <joint name="left_wheel" class="wheel_joint"/>
        <inertial pos="0 0 0" mass="0.005" diaginertia="5.3e-7 1.0e-6 5.3e-7"/>
        <geom name="left_wheel" class="wheel"/>
      </body>
      <body name="right_wheel" pos="0 -0.0265 0.0205">
        <joint name="right_wheel" class="wheel_joint"/>
        <inertial pos="0 0 0" mass="0.005" diaginertia="5.3e-7 1.0e-6 5.3e-7"/>
        <geom name="right_wheel" class="wheel"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <intvelocity name="left_wheel" class="stepper" joint="left_wheel"/>
    <intvelocity name="right_wheel" class="stepper" joint="right_wheel"/>
  </actuator>

  <sensor>
    <jointpos name="left_wheel_angle" joint="left_wheel"/>
    <jointpos name="right_wheel_angle" joint="right_wheel"/>
  </sensor>
</mujoco>
