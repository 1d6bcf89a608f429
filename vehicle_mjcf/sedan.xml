<!--
  lkbench mid-size sedan: full-vehicle multi-body model (paper Section 2.2).

  Frames (ISO 8855): x forward, y left, z up. Design position: the chassis frame
  coincides with the world frame, its origin on the road under the centre of the front
  axle. Units SI (m, kg, N, s, rad).

  Topology
    chassis (free)
      lower_arm_f?  6-DOF bushing at the chassis mount (3 slide + 3 hinge)
        knuckle_f?  ball joint at the lower ball joint (lbj)
          wheel_f?  spin hinge about the wheel axis (local y)
      upper_arm_f?  6-DOF bushing; outer end closed onto the knuckle by a connect
      rack          slide along y, driven by a joint equality (the steering command)
      lower_link_r?, upper_link_r?  6-DOF bushings; axle end closed by connects
    rear_axle (free)   rigid axle located by the four links
      wheel_r?      spin hinge
  Tie rods are spatial tendons rack end -> steering arm held at their design length by
  tendon equalities. Springs and shock absorbers are spatial tendons between hardpoint
  sites (stiffness with a preload rest length / damping). The front stabilizer bar is a
  fixed tendon on the two lower-arm bushing hinges about x (torsion of the bar).

  Bushing frames: x is the axial direction of the bushing (the arm's pivot axis), so
  bush_rx is the bushing torsion that the arm swings through. Bushing stiffness and
  damping (six of each) are not written here: lkbench sets every joint of the bush_*
  classes from the [bushing] table of vehicle.toml.

  Tires are force elements computed by lkbench (lkbench/vehicle/tire.py) at the wheel
  bodies; no geom takes MuJoCo contact. lkbench also adds the brakes (an actuator per wheel
  spin), the bump and rebound stops (a deadband tendon spring per wheel), the centre of
  pressure of the aerodynamic drag and the rolling resistance from vehicle.toml
  (lkbench/vehicle/mjcf.py). Masses and inertias are explicit <inertial>
  elements; geoms are visual only.
-->
<mujoco model="lkbench_sedan">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast">
    <flag contact="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" density="0" rgba="0.6 0.6 0.65 1"/>
    <site size="0.012" rgba="1 0.3 0.1 1"/>
    <equality solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <default class="bush_tx"><joint type="slide" axis="1 0 0"/></default>
    <default class="bush_ty"><joint type="slide" axis="0 1 0"/></default>
    <default class="bush_tz"><joint type="slide" axis="0 0 1"/></default>
    <default class="bush_rx"><joint type="hinge" axis="1 0 0"/></default>
    <default class="bush_ry"><joint type="hinge" axis="0 1 0"/></default>
    <default class="bush_rz"><joint type="hinge" axis="0 0 1"/></default>
    <default class="spin"><joint type="hinge" axis="0 1 0" damping="0.05"/></default>
    <default class="arm"><geom type="capsule" size="0.015" rgba="0.3 0.3 0.35 1"/></default>
    <default class="tire">
      <geom type="cylinder" size="0.335 0.1" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
    </default>
    <!-- spring: stiffness [N/m], springlength = free length [m] (preload at design) -->
    <default class="spring_front"><tendon stiffness="50000" springlength="0.676" width="0.02"/></default>
    <default class="spring_rear"><tendon stiffness="27000" springlength="0.486" width="0.02"/></default>
    <default class="shock_front"><tendon damping="3500" width="0.012"/></default>
    <default class="shock_rear"><tendon damping="2500" width="0.012"/></default>
  </default>

  <worldbody>
    <light pos="0 0 6" dir="0 0 -1"/>
    <geom name="road" type="plane" size="200 200 0.1" rgba="0.35 0.38 0.35 1"/>

    <body name="chassis">
      <freejoint name="chassis"/>
      <inertial pos="-1.1515 0 0.5789" mass="1378" diaginertia="550 2000 2180"/>
      <geom type="box" pos="-1.2 0 0.75" size="2.2 0.82 0.3" rgba="0.2 0.35 0.6 0.35"/>
      <!-- chassis-side hardpoints -->
      <site name="lap_fl" pos="0 0.35 0.17"/>
      <site name="lap_fr" pos="0 -0.35 0.17"/>
      <site name="uap_fl" pos="0 0.42 0.58"/>
      <site name="uap_fr" pos="0 -0.42 0.58"/>
      <site name="spring_top_fl" pos="0 0.58 0.72"/>
      <site name="spring_top_fr" pos="0 -0.58 0.72"/>
      <site name="shock_top_fl" pos="0.04 0.56 0.72"/>
      <site name="shock_top_fr" pos="0.04 -0.56 0.72"/>
      <site name="rack_mount" pos="-0.13 0 0.2690"/>
      <site name="llp_rl" pos="-2.25 0.55 0.165"/>
      <site name="llp_rr" pos="-2.25 -0.55 0.165"/>
      <site name="ulp_rl" pos="-2.40 0.30 0.45"/>
      <site name="ulp_rr" pos="-2.40 -0.30 0.45"/>
      <site name="spring_top_rl" pos="-2.75 0.50 0.78"/>
      <site name="spring_top_rr" pos="-2.75 -0.50 0.78"/>
      <site name="shock_top_rl" pos="-2.65 0.58 0.75"/>
      <site name="shock_top_rr" pos="-2.65 -0.58 0.75"/>

      <!-- ===================== front left double wishbone ===================== -->
      <body name="lower_arm_fl" pos="0 0.35 0.17">
        <joint name="lower_arm_fl_tx" class="bush_tx"/>
        <joint name="lower_arm_fl_ty" class="bush_ty"/>
        <joint name="lower_arm_fl_tz" class="bush_tz"/>
        <joint name="lower_arm_fl_rx" class="bush_rx"/>
        <joint name="lower_arm_fl_ry" class="bush_ry"/>
        <joint name="lower_arm_fl_rz" class="bush_rz"/>
        <inertial pos="0 0.185 -0.01" mass="4" diaginertia="0.08 0.06 0.14"/>
        <geom class="arm" fromto="0 0 0 0 0.37 -0.02"/>
        <site name="lbj_fl" pos="0 0.37 -0.02"/>
        <site name="spring_low_fl" pos="0 0.27 -0.0146"/>
        <site name="shock_low_fl" pos="0.04 0.25 -0.0135"/>
        <body name="knuckle_fl" pos="0 0.37 -0.02">
          <joint name="knuckle_fl_ball" type="ball"/>
          <inertial pos="0 -0.02 0.18" mass="8" diaginertia="0.05 0.05 0.05"/>
          <geom class="arm" fromto="0 0 0 0 -0.06 0.40"/>
          <geom class="arm" fromto="0 -0.015 0.10 -0.13 -0.015 0.10"/>
          <site name="ubj_kn_fl" pos="0 -0.06 0.40"/>
          <site name="tro_fl" pos="-0.13 -0.015 0.10"/>
          <body name="wheel_fl" pos="0 0.07 0.17">
            <joint name="wheel_fl_spin" class="spin"/>
            <inertial pos="0 0 0" mass="20" diaginertia="0.6 1.0 0.6"/>
            <geom class="tire"/>
            <site name="wheel_center_fl"/>
          </body>
        </body>
      </body>
      <body name="upper_arm_fl" pos="0 0.42 0.58">
        <joint name="upper_arm_fl_tx" class="bush_tx"/>
        <joint name="upper_arm_fl_ty" class="bush_ty"/>
        <joint name="upper_arm_fl_tz" class="bush_tz"/>
        <joint name="upper_arm_fl_rx" class="bush_rx"/>
        <joint name="upper_arm_fl_ry" class="bush_ry"/>
        <joint name="upper_arm_fl_rz" class="bush_rz"/>
        <inertial pos="0 0.12 -0.015" mass="2.5" diaginertia="0.03 0.03 0.06"/>
        <geom class="arm" fromto="0 0 0 0 0.24 -0.03"/>
        <site name="ubj_fl" pos="0 0.24 -0.03"/>
      </body>

      <!-- ===================== front right double wishbone ==================== -->
      <body name="lower_arm_fr" pos="0 -0.35 0.17">
        <joint name="lower_arm_fr_tx" class="bush_tx"/>
        <joint name="lower_arm_fr_ty" class="bush_ty"/>
        <joint name="lower_arm_fr_tz" class="bush_tz"/>
        <joint name="lower_arm_fr_rx" class="bush_rx"/>
        <joint name="lower_arm_fr_ry" class="bush_ry"/>
        <joint name="lower_arm_fr_rz" class="bush_rz"/>
        <inertial pos="0 -0.185 -0.01" mass="4" diaginertia="0.08 0.06 0.14"/>
        <geom class="arm" fromto="0 0 0 0 -0.37 -0.02"/>
        <site name="lbj_fr" pos="0 -0.37 -0.02"/>
        <site name="spring_low_fr" pos="0 -0.27 -0.0146"/>
        <site name="shock_low_fr" pos="0.04 -0.25 -0.0135"/>
        <body name="knuckle_fr" pos="0 -0.37 -0.02">
          <joint name="knuckle_fr_ball" type="ball"/>
          <inertial pos="0 0.02 0.18" mass="8" diaginertia="0.05 0.05 0.05"/>
          <geom class="arm" fromto="0 0 0 0 0.06 0.40"/>
          <geom class="arm" fromto="0 0.015 0.10 -0.13 0.015 0.10"/>
          <site name="ubj_kn_fr" pos="0 0.06 0.40"/>
          <site name="tro_fr" pos="-0.13 0.015 0.10"/>
          <body name="wheel_fr" pos="0 -0.07 0.17">
            <joint name="wheel_fr_spin" class="spin"/>
            <inertial pos="0 0 0" mass="20" diaginertia="0.6 1.0 0.6"/>
            <geom class="tire"/>
            <site name="wheel_center_fr"/>
          </body>
        </body>
      </body>
      <body name="upper_arm_fr" pos="0 -0.42 0.58">
        <joint name="upper_arm_fr_tx" class="bush_tx"/>
        <joint name="upper_arm_fr_ty" class="bush_ty"/>
        <joint name="upper_arm_fr_tz" class="bush_tz"/>
        <joint name="upper_arm_fr_rx" class="bush_rx"/>
        <joint name="upper_arm_fr_ry" class="bush_ry"/>
        <joint name="upper_arm_fr_rz" class="bush_rz"/>
        <inertial pos="0 -0.12 -0.015" mass="2.5" diaginertia="0.03 0.03 0.06"/>
        <geom class="arm" fromto="0 0 0 0 -0.24 -0.03"/>
        <site name="ubj_fr" pos="0 -0.24 -0.03"/>
      </body>

      <!-- ===================== rack-and-pinion steering ======================= -->
      <!-- rack travel +y turns the wheels right: steering arms trail the axle by 0.13 m.
           Zero bump steer: each tie rod lies on the line from its outer point to the
           front-view instant centre of the wishbones, its inner point on the line through
           the two arm pivots. -->
      <body name="rack" pos="-0.13 0 0.2690">
        <joint name="rack" type="slide" axis="0 1 0" damping="50"/>
        <inertial pos="0 0 0" mass="3" diaginertia="0.13 0.001 0.13"/>
        <geom class="arm" fromto="0 -0.3669 0 0 0.3669 0" size="0.02"/>
        <site name="rack_end_l" pos="0 0.3669 0"/>
        <site name="rack_end_r" pos="0 -0.3669 0"/>
      </body>

      <!-- ===================== rear four-link (chassis side) ================== -->
      <!-- link frames: x = bushing axis (pivot axis), y = along the link to the axle.
           The lower links rise 0.035 m towards the axle: with the roll axis set by the
           triangulated upper links this cancels the axle's roll steer. -->
      <body name="lower_link_rl" pos="-2.25 0.55 0.165" xyaxes="0 1 0 -0.99756 0 0.06983">
        <joint name="lower_link_rl_tx" class="bush_tx"/>
        <joint name="lower_link_rl_ty" class="bush_ty"/>
        <joint name="lower_link_rl_tz" class="bush_tz"/>
        <joint name="lower_link_rl_rx" class="bush_rx"/>
        <joint name="lower_link_rl_ry" class="bush_ry"/>
        <joint name="lower_link_rl_rz" class="bush_rz"/>
        <inertial pos="0 0.2506 0" mass="3" diaginertia="0.0628 0.003 0.0628"/>
        <geom class="arm" fromto="0 0 0 0 0.50122 0"/>
        <site name="lle_rl" pos="0 0.50122 0"/>
      </body>
      <body name="lower_link_rr" pos="-2.25 -0.55 0.165" xyaxes="0 1 0 -0.99756 0 0.06983">
        <joint name="lower_link_rr_tx" class="bush_tx"/>
        <joint name="lower_link_rr_ty" class="bush_ty"/>
        <joint name="lower_link_rr_tz" class="bush_tz"/>
        <joint name="lower_link_rr_rx" class="bush_rx"/>
        <joint name="lower_link_rr_ry" class="bush_ry"/>
        <joint name="lower_link_rr_rz" class="bush_rz"/>
        <inertial pos="0 0.2506 0" mass="3" diaginertia="0.0628 0.003 0.0628"/>
        <geom class="arm" fromto="0 0 0 0 0.50122 0"/>
        <site name="lle_rr" pos="0 0.50122 0"/>
      </body>
      <body name="upper_link_rl" pos="-2.40 0.30 0.45" xyaxes="0.4961 0.8682 0 -0.8682 0.4961 0">
        <joint name="upper_link_rl_tx" class="bush_tx"/>
        <joint name="upper_link_rl_ty" class="bush_ty"/>
        <joint name="upper_link_rl_tz" class="bush_tz"/>
        <joint name="upper_link_rl_rx" class="bush_rx"/>
        <joint name="upper_link_rl_ry" class="bush_ry"/>
        <joint name="upper_link_rl_rz" class="bush_rz"/>
        <inertial pos="0 0.2016 0" mass="2" diaginertia="0.027 0.002 0.027"/>
        <geom class="arm" fromto="0 0 0 0 0.4031 0"/>
        <site name="ule_rl" pos="0 0.4031 0"/>
      </body>
      <body name="upper_link_rr" pos="-2.40 -0.30 0.45" xyaxes="-0.4961 0.8682 0 -0.8682 -0.4961 0">
        <joint name="upper_link_rr_tx" class="bush_tx"/>
        <joint name="upper_link_rr_ty" class="bush_ty"/>
        <joint name="upper_link_rr_tz" class="bush_tz"/>
        <joint name="upper_link_rr_rx" class="bush_rx"/>
        <joint name="upper_link_rr_ry" class="bush_ry"/>
        <joint name="upper_link_rr_rz" class="bush_rz"/>
        <inertial pos="0 0.2016 0" mass="2" diaginertia="0.027 0.002 0.027"/>
        <geom class="arm" fromto="0 0 0 0 0.4031 0"/>
        <site name="ule_rr" pos="0 0.4031 0"/>
      </body>
    </body>

    <!-- ===================== rear rigid axle ================================== -->
    <body name="rear_axle" pos="-2.75 0 0.32">
      <freejoint name="rear_axle"/>
      <inertial pos="0 0 0" mass="50" diaginertia="10.7 0.5 10.7"/>
      <geom class="arm" fromto="0 -0.79 0 0 0.79 0" size="0.04"/>
      <site name="lle_ax_rl" pos="0 0.55 -0.12"/>
      <site name="lle_ax_rr" pos="0 -0.55 -0.12"/>
      <site name="ule_ax_rl" pos="0 0.50 0.13"/>
      <site name="ule_ax_rr" pos="0 -0.50 0.13"/>
      <site name="spring_low_rl" pos="0 0.50 0.08"/>
      <site name="spring_low_rr" pos="0 -0.50 0.08"/>
      <site name="shock_low_rl" pos="0.05 0.58 0.05"/>
      <site name="shock_low_rr" pos="0.05 -0.58 0.05"/>
      <body name="wheel_rl" pos="0 0.79 0">
        <joint name="wheel_rl_spin" class="spin"/>
        <inertial pos="0 0 0" mass="20" diaginertia="0.6 1.0 0.6"/>
        <geom class="tire"/>
        <site name="wheel_center_rl"/>
      </body>
      <body name="wheel_rr" pos="0 -0.79 0">
        <joint name="wheel_rr_spin" class="spin"/>
        <inertial pos="0 0 0" mass="20" diaginertia="0.6 1.0 0.6"/>
        <geom class="tire"/>
        <site name="wheel_center_rr"/>
      </body>
    </body>
  </worldbody>

  <tendon>
    <spatial name="tie_rod_fl" width="0.01"><site site="rack_end_l"/><site site="tro_fl"/></spatial>
    <spatial name="tie_rod_fr" width="0.01"><site site="rack_end_r"/><site site="tro_fr"/></spatial>
    <spatial name="spring_fl" class="spring_front"><site site="spring_top_fl"/><site site="spring_low_fl"/></spatial>
    <spatial name="spring_fr" class="spring_front"><site site="spring_top_fr"/><site site="spring_low_fr"/></spatial>
    <spatial name="shock_fl" class="shock_front"><site site="shock_top_fl"/><site site="shock_low_fl"/></spatial>
    <spatial name="shock_fr" class="shock_front"><site site="shock_top_fr"/><site site="shock_low_fr"/></spatial>
    <spatial name="spring_rl" class="spring_rear"><site site="spring_top_rl"/><site site="spring_low_rl"/></spatial>
    <spatial name="spring_rr" class="spring_rear"><site site="spring_top_rr"/><site site="spring_low_rr"/></spatial>
    <spatial name="shock_rl" class="shock_rear"><site site="shock_top_rl"/><site site="shock_low_rl"/></spatial>
    <spatial name="shock_rr" class="shock_rear"><site site="shock_top_rr"/><site site="shock_low_rr"/></spatial>
    <!-- stabilizer bar: torque k*(q_fl + q_fr) resists opposite wheel travel
         (a lower-arm rotation +q about x lifts the left wheel and lowers the right) -->
    <fixed name="stabilizer_front" stiffness="1500">
      <joint joint="lower_arm_fl_rx" coef="1"/>
      <joint joint="lower_arm_fr_rx" coef="1"/>
    </fixed>
  </tendon>

  <equality>
    <!-- closed loops: upper ball joints, tie rods, rear link-to-axle ball joints -->
    <connect name="ubj_fl" site1="ubj_fl" site2="ubj_kn_fl"/>
    <connect name="ubj_fr" site1="ubj_fr" site2="ubj_kn_fr"/>
    <tendon name="tie_rod_fl" tendon1="tie_rod_fl"/>
    <tendon name="tie_rod_fr" tendon1="tie_rod_fr"/>
    <connect name="lower_link_rl" site1="lle_rl" site2="lle_ax_rl"/>
    <connect name="lower_link_rr" site1="lle_rr" site2="lle_ax_rr"/>
    <connect name="upper_link_rl" site1="ule_rl" site2="ule_ax_rl"/>
    <connect name="upper_link_rr" site1="ule_rr" site2="ule_ax_rr"/>
    <!-- steering drive: rack position = polycoef[0], set from the steering command -->
    <joint name="rack_drive" joint1="rack"/>
  </equality>

  <actuator>
    <!-- rear-wheel drive torque [N m] from the speed controller -->
    <motor name="drive_rl" joint="wheel_rl_spin"/>
    <motor name="drive_rr" joint="wheel_rr_spin"/>
  </actuator>
</mujoco>
