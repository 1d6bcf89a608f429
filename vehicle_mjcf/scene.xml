<!--
  The world lkbench builds a vehicle of [subsystems] into (lkbench/vehicle/assembly.py):
  the road plane z = 0, a light and the simulation options. The road is drawn only: the
  tires are force elements against z = 0 computed by lkbench (lkbench/vehicle/tire.c), no
  geom takes MuJoCo contact. The multi-body plant sets the timestep, integrator and solver
  from its options ([plants.multibody], docs/model.md).
-->
<mujoco model="lkbench">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <light pos="0 0 6" dir="0 0 -1"/>
    <geom name="road" type="plane" size="200 200 0.1" contype="0" conaffinity="0"
          rgba="0.35 0.38 0.35 1"/>
  </worldbody>
</mujoco>
