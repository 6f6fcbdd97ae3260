<mujoco model="platform">
  <!-- The robot test bed of thesis §4.5.1: sources of each number in README.md. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.004" integrator="implicitfast"/>

  <visual>
    <!-- Shadows and multisampling dominate a CPU render's cost and the detector needs neither;
         flat discs need no stacks (the 16 default cost ~1.3 ms a 960x540 frame). -->
    <quality shadowsize="0" offsamples="0" numstacks="2" numquads="1"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
    <global offwidth="960" offheight="540"/>
  </visual>

  <default>
    <default class="marking">
      <geom type="box" contype="0" conaffinity="0" group="1" rgba="0.55 0.55 0.55 1"/>
    </default>
    <default class="panel">
      <light type="spot" dir="0 0 -1" cutoff="75" exponent="2" castshadow="false" active="false"
             attenuation="0.35 0.2 0.05" diffuse="0.26 0.26 0.25" ambient="0.045 0.045 0.045"
             specular="0 0 0"/>
    </default>
  </default>

  <worldbody>
    <light name="ceiling" pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false" diffuse="0.6 0.6 0.6"/>
    <!-- The lab's ceiling (scene.lighting: ceiling): two rows of three fluorescent panels
         2.9 m above the table, 1.2 m apart in x and 1.4 m in y; light falls off away from
         each panel (attenuation), so the table is brighter under them than between and at
         its edges. The world builder switches these on and the uniform lights off. -->
    <light name="panel_0" class="panel" pos="-1.2 -0.7 2.9"/>
    <light name="panel_1" class="panel" pos="0 -0.7 2.9"/>
    <light name="panel_2" class="panel" pos="1.2 -0.7 2.9"/>
    <light name="panel_3" class="panel" pos="-1.2 0.7 2.9"/>
    <light name="panel_4" class="panel" pos="0 0.7 2.9"/>
    <light name="panel_5" class="panel" pos="1.2 0.7 2.9"/>
    <!-- The room's floor 75 cm below the table top (a table's height): seen past the table's
         edges in the 16:9 modes, and where a robot that drives off the table ends up. -->
    <geom name="room_floor" type="plane" size="6 6 1" pos="0 0 -0.75" rgba="0.4 0.4 0.42 1"/>
    <!-- Table top: 3.0 x 2.5 m, its surface at z = 0, no walls. Robots touch a plane (cheap
         analytic contacts with the wheels); a robot whose centre passes the table's edge
         has left the platform, and the simulator stops the run there. size[2] is the
         plane's render grid spacing: a fine grid costs the CPU renderer ~3x a frame. -->
    <geom name="platform" type="plane" size="1.5 1.25 0.5" rgba="0.93 0.93 0.9 1"/>
    <!-- The search space X, 2.4 x 1.75 m, outlined by 1 cm lines just outside it. -->
    <body name="search_space">
      <site name="search_space" type="box" size="1.2 0.875 0.0001" group="5"/>
      <geom name="edge_north" class="marking" size="1.21 0.005 0.0001" pos="0 0.88 0.0001"/>
      <geom name="edge_south" class="marking" size="1.21 0.005 0.0001" pos="0 -0.88 0.0001"/>
      <geom name="edge_east" class="marking" size="0.005 0.885 0.0001" pos="1.205 0 0.0001"/>
      <geom name="edge_west" class="marking" size="0.005 0.885 0.0001" pos="-1.205 0 0.0001"/>
    </body>
    <!-- Global eye: Logitech C920, 2.5 m above the centre, looking down; image up = +y.
         fovy 43.3 deg is the C920's vertical field of view in its 16:9 modes. -->
    <camera name="global_eye" pos="0 0 2.5" fovy="43.3"/>
  </worldbody>
</mujoco>
