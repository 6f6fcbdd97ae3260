<mujoco model="mcx2">
  <!-- Blade mCX2 coaxial micro-helicopter (thesis §6.2). Sources of each number: README.md. -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="mcx2">
      <geom density="0"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2"/>
        <default class="rotor">
          <geom type="cylinder" size="0.095 0.0008" rgba="0.2 0.2 0.2 0.35"/>
        </default>
        <default class="marker">
          <geom type="sphere" size="0.00475" rgba="0.9 0.9 0.9 1"/>
        </default>
      </default>
      <default class="collision">
        <geom group="3" condim="3" friction="0.8 0.005 0.0001"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Body frame: origin at the centre of gravity, x forward (nose), y left, z up (ENU). -->
    <body name="mcx2" childclass="mcx2">
      <freejoint name="root"/>
      <!-- 28 g in all; inertia of a 20 cm fuselage with its rotors (a guess until identified). -->
      <inertial pos="0 0 0" mass="0.028" diaginertia="2.2e-5 4.0e-5 3.2e-5"/>
      <geom name="fuselage" class="visual" type="capsule" size="0.012" fromto="-0.1 0 -0.01 0.06 0 -0.01"
            rgba="0.85 0.1 0.1 1"/>
      <geom name="mast" class="visual" type="cylinder" size="0.002" fromto="0 0 -0.01 0 0 0.06"
            rgba="0.5 0.5 0.5 1"/>
      <geom name="lower_rotor" class="rotor" pos="0 0 0.025"/>
      <geom name="upper_rotor" class="rotor" pos="0 0 0.045"/>
      <!-- Bell-type stabiliser bar above the upper rotor. -->
      <geom name="flybar" class="visual" type="capsule" size="0.0015" fromto="0 -0.06 0.058 0 0.06 0.058"
            rgba="0.1 0.1 0.1 1"/>
      <!-- The retrofitted marker bar along body y, with four 9.5 mm Vicon markers. -->
      <geom name="marker_bar" class="visual" type="capsule" size="0.002" fromto="0 -0.1 -0.025 0 0.1 -0.025"
            rgba="0.3 0.3 0.3 1"/>
      <geom name="marker_left" class="marker" pos="0 0.1 -0.025"/>
      <geom name="marker_right" class="marker" pos="0 -0.1 -0.025"/>
      <geom name="marker_front" class="marker" pos="0.06 0 -0.01"/>
      <geom name="marker_tail" class="marker" pos="-0.1 0 -0.01"/>
      <!-- The rotor discs' swept volume and the fuselage, for telling a crash (walls,
           other helicopters); massless like every geom here (the inertial is explicit). -->
      <geom name="rotor_disc" class="collision" type="cylinder" size="0.095 0.012" pos="0 0 0.035"/>
      <geom name="body_hull" class="collision" type="capsule" size="0.012" fromto="-0.1 0 -0.01 0.06 0 -0.01"/>
      <!-- Landing skids: what touches the floor. -->
      <geom name="skid_left" class="collision" type="capsule" size="0.002" fromto="-0.03 0.03 -0.045 0.03 0.03 -0.045"/>
      <geom name="skid_right" class="collision" type="capsule" size="0.002" fromto="-0.03 -0.03 -0.045 0.03 -0.03 -0.045"/>
      <site name="rotor_hub" pos="0 0 0" size="0.003" group="4"/>
      <site name="imu" pos="0 0 0" size="0.003" group="4"/>
    </body>
  </worldbody>

  <actuator>
    <!-- Forces and moments at the centre of gravity, in the body frame. The helicopter
         device (plant side) computes them from the stick inputs: rotor speeds with motor
         lag for thrust and yaw, the flybar-stabilised tilt for the cyclic moments. -->
    <motor name="thrust" site="rotor_hub" gear="0 0 1 0 0 0" ctrlrange="0 0.6"/>
    <motor name="roll" site="rotor_hub" gear="0 0 0 1 0 0" ctrlrange="-0.002 0.002"/>
    <motor name="pitch" site="rotor_hub" gear="0 0 0 0 1 0" ctrlrange="-0.002 0.002"/>
    <motor name="yaw" site="rotor_hub" gear="0 0 0 0 0 1" ctrlrange="-0.004 0.004"/>
  </actuator>

  <custom>
    <!-- The plant behind the stick inputs (read by rcsim/devices/helicopter.py by name).
         Gains are the identified model (6.38) in SI; the lags and the flybar response are
         guesses, chosen so that the response near hover matches (6.38). -->
    <numeric name="gain_bx" data="17.7"/>         <!-- m/s² per unit ux: forward accel -->
    <numeric name="gain_by" data="20.9"/>         <!-- m/s² per unit uy: leftward accel -->
    <numeric name="gain_bz" data="17.8"/>         <!-- m/s² per unit uz: thrust / mass -->
    <numeric name="gain_bpsi" data="111.0"/>      <!-- rad/s² per unit upsi: yaw accel -->
    <numeric name="drag_kx" data="-0.5"/>         <!-- 1/s: forward drag -->
    <numeric name="drag_ky" data="-0.4"/>         <!-- 1/s: lateral drag -->
    <numeric name="yaw_damping" data="-5.0"/>     <!-- 1/s: heading-hold gyro -->
    <numeric name="motor_lag" data="0.04"/>       <!-- s: rotor speed time constant (guess) -->
    <numeric name="flybar_frequency" data="25.0"/> <!-- rad/s: tilt response (guess) -->
    <numeric name="flybar_damping" data="0.9"/>   <!-- tilt response damping ratio (guess) -->
    <numeric name="max_tilt" data="0.52"/>        <!-- rad (30°): the cyclic's authority (guess) -->
    <!-- Effects (6.5) leaves out, off here; a scenario's plant section or profile sets them. -->
    <numeric name="gain_bx_backward" data="17.7"/> <!-- m/s² per unit -ux: backward flight -->
    <numeric name="battery_sag" data="0"/>        <!-- thrust lost per minute of flight -->
    <numeric name="ground_effect" data="0"/>      <!-- 1: Cheeseman-Bennett near the floor -->
    <numeric name="servo_backlash" data="0"/>     <!-- stick units: the cyclic servos' dead band -->
    <numeric name="cyclic_phase" data="0"/>       <!-- rad: the cyclic's response turned from its axis (off-axis coupling) -->
    <numeric name="downwash" data="0"/>           <!-- 1: its wake pushes down a helicopter below -->
    <numeric name="air_density" data="1.18"/>     <!-- kg/m³: Zurich, ~410 m, 20 °C -->
    <numeric name="wake_spreading" data="0.1"/>   <!-- the wake's width growth per metre of depth (round jet) -->
  </custom>

  <sensor>
    <framepos name="position" objtype="site" objname="imu"/>
    <framequat name="orientation" objtype="site" objname="imu"/>
    <gyro name="gyro" site="imu"/>
  </sensor>
</mujoco>
