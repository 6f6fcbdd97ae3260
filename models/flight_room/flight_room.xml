<mujoco model="flight_room">
  <!-- The RCopterX room (thesis §6.2): 3 x 3 x 2.5 m, of which 2 x 2 x 2.5 m may be flown. -->
  <compiler angle="radian" autolimits="true"/>

  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.35 0.35 0.35" specular="0 0 0"/>
  </visual>

  <default>
    <default class="wall">
      <geom type="box" rgba="0.85 0.85 0.88 0.25" group="1"/>
    </default>
    <default class="edge">
      <geom type="box" contype="0" conaffinity="0" group="1" rgba="0.1 0.6 0.1 1"/>
    </default>
  </default>

  <worldbody>
    <light name="ceiling" pos="0 0 2.5" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="1.5 1.5 0.5" rgba="0.55 0.55 0.58 1"/>
    <geom name="wall_north" class="wall" size="1.5 0.01 1.25" pos="0 1.51 1.25"/>
    <geom name="wall_south" class="wall" size="1.5 0.01 1.25" pos="0 -1.51 1.25"/>
    <geom name="wall_east" class="wall" size="0.01 1.5 1.25" pos="1.51 0 1.25"/>
    <geom name="wall_west" class="wall" size="0.01 1.5 1.25" pos="-1.51 0 1.25"/>
    <!-- The ceiling over the walls' tops (the room's 2.5 m, §6.2): it collides too. -->
    <geom name="ceiling" class="wall" size="1.5 1.5 0.01" pos="0 0 2.51"/>
    <!-- The flyable volume: 2 x 2 m on the floor, 2.5 m high; its floor outline marked. -->
    <site name="flyable_volume" type="box" size="1 1 1.25" pos="0 0 1.25" group="5"
          rgba="0.1 0.6 0.1 0.05"/>
    <geom name="edge_north" class="edge" size="1.0 0.005 0.001" pos="0 1 0.001"/>
    <geom name="edge_south" class="edge" size="1.0 0.005 0.001" pos="0 -1 0.001"/>
    <geom name="edge_east" class="edge" size="0.005 1.0 0.001" pos="1 0 0.001"/>
    <geom name="edge_west" class="edge" size="0.005 1.0 0.001" pos="-1 0 0.001"/>
    <camera name="overview" pos="2.4 -2.4 2.2" xyaxes="1 1 0 -0.4 0.4 1"/>
  </worldbody>
</mujoco>
