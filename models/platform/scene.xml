<mujoco model="platform scene">
  <include file="platform.xml"/>

  <worldbody>
    <!-- Room floor under the table, so the platform can be opened alone and seen in context. -->
    <geom name="room_floor" type="plane" size="4 4 0.1" pos="0 0 -0.75" rgba="0.4 0.4 0.42 1"/>
  </worldbody>
</mujoco>
