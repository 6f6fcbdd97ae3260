<mujoco model="platform scene">
  <!-- The platform alone (its room floor is in platform.xml): python -m mujoco.viewer
       --mjcf models/platform/scene.xml -->
  <include file="platform.xml"/>
</mujoco>
