<mujoco model="ptz_camera scene">
  <include file="ptz_camera.xml"/>

  <worldbody>
    <light name="top" pos="0 0 4" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="4 4 0.5" rgba="0.6 0.6 0.6 1"/>
  </worldbody>
</mujoco>
