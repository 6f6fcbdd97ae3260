<mujoco model="epuck scene">
  <option timestep="0.004" integrator="implicitfast"/>

  <include file="epuck.xml"/>

  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
  </visual>

  <worldbody>
    <light name="top" pos="0 0 2" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="1 1 0.05" rgba="0.85 0.85 0.85 1"/>
    <camera name="above" pos="0 0 0.5" fovy="40"/>
  </worldbody>
</mujoco>
