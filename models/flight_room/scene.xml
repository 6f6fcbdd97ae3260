<mujoco model="flight_room scene">
  <include file="flight_room.xml"/>

  <option timestep="0.002" integrator="implicitfast"/>
</mujoco>
