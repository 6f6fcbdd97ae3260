<mujoco model="mcx2 scene">
  <include file="mcx2.xml"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
  </visual>

  <worldbody>
    <light name="top" pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="2 2 0.5" rgba="0.8 0.8 0.8 1"/>
    <camera name="side" pos="0.8 -0.8 0.5" xyaxes="1 1 0 -0.3 0.3 1"/>
  </worldbody>

  <keyframe>
    <!-- Standing on its skids. -->
    <key name="home" qpos="0 0 0.047 1 0 0 0"/>
  </keyframe>
</mujoco>
