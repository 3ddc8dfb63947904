<?xml version="1.0"?>
<!--
  planar2 as an MJCF model for MuJoCo: the arm of robots/planar2.urdf, with the
  same inertial parameters, frames, joint axes and gravity, for the MuJoCo
  example of the Python package (python/examples/mujoco_planar2.py).

  Every number here is the URDF's unless stated otherwise; planar2.urdf's
  comment derives them (two solid bodies per link, parallel-axis theorem).
  python/tests/test_mujoco.py checks that this file and the URDF describe
  the same arm: MuJoCo's mass matrix (mj_fullM), bias forces (qfrc_bias) and
  gravity forces at random states against `dcarc robot inspect --json` /
  `dcarc robot forward --json` of planar2.urdf, to 1e-9 relative.

  Frames. The world frame is the URDF's base_link. Body link1 is the URDF's
  link1 frame: the shoulder's origin rpy = (pi/2, 0, 0), stated here as
  xyaxes = "1 0 0 0 0 1", i.e. the link frame's x axis is the base's +x and
  its y axis the base's +z (up), so its z axis (the joint axis) is the
  base's -y: the arm moves in the base's vertical x-z plane, gravity in the
  plane. Body link2 sits l1 = 0.36 m along link1's x axis (the elbow's
  origin xyz), with no rotation. The site "tool" is the URDF's massless tool
  frame, l2 = 0.32 m along link2's x axis.

  Inertia. <inertial pos> is the URDF's <inertial><origin xyz> (the centre of
  mass in the link frame); the URDF's inertial rpy is 0 and its products of
  inertia are 0, so diaginertia = (ixx, iyy, izz) about the centre of mass
  in the link frame's axes. inertiafromgeom="false": the geoms below are
  drawing only, they carry no mass.

  What is switched off, so that MuJoCo integrates the same ODE as dcarc's
  simulator,  M(q) q'' + C(q, q') q' + G(q) + f_v q' + f_c tanh(q'/v_c) = tau:
  - contacts: contype = conaffinity = 0 on every geom, and <flag contact="disable"/>;
  - joint limits: the URDF's ranges are kept for reference but limited="false"
    (dcarc's simulator does not enforce joint limits; the scenarios'
    references stay inside them);
  - armature 0 (MuJoCo's default, stated): the URDF has no rotor inertia and
    dcarc adds none unless [plant] rotor_inertia says so;
  - frictionloss 0: MuJoCo's frictionloss is a constraint-based (dry,
    non-smooth) Coulomb model solved by its constraint solver, not the smooth
    f_c tanh(q'/v_c) of dcarc's plant. The example adds f_c tanh(q'/v_c) to
    qfrc_passive itself (a mjcb_passive callback), so that it is evaluated at
    every stage of every integrator step, exactly like the rest of the
    dynamics. f_c = the URDF's <dynamics friction>: 2.0 N m (shoulder),
    1.0 N m (elbow); v_c = dcarc's default 0.01 rad/s ([plant.friction]).
  - damping = the URDF's <dynamics damping>: f_v = 1.0 N m s/rad (shoulder),
    0.5 N m s/rad (elbow), MuJoCo's viscous joint damping (qfrc_damper =
    -damping q'), which is dcarc's f_v q'.

  Integrator. RK4 (classical 4-stage Runge-Kutta), the method of dcarc's
  sampled loop ("hold and integrate": `substeps` RK4 steps of T_s/substeps
  per sample with tau held). timestep = 0.00025 s = T_s / substeps of
  examples/arm/planar2_mujoco.toml (T_s = 1e-3 s, 4 substeps); the example
  sets opt.timestep from the scenario in any case. MuJoCo's default, the
  semi-implicit Euler step (implicit in the joint damping), is a first-order
  method: with it the comparison would measure Euler's error, not the
  controller (python/README.md gives the numbers for both).

  Actuators: one motor per joint, gear 1, so qfrc_actuator = ctrl = tau in
  N m; no ctrlrange (the controller's tau_max already clips, as in dcarc).
-->
<mujoco model="planar2">
  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>

  <!-- gravity: dcarc's and pinocchio's default (0, 0, -9.81) m/s^2 in the base frame. -->
  <option timestep="0.00025" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <default>
    <!-- armature 0, frictionloss 0: see above. -->
    <joint type="hinge" armature="0" frictionloss="0" limited="false"/>
    <!-- contype = conaffinity = 0: no geom ever collides; group 1: MuJoCo's visual group -->
    <geom contype="0" conaffinity="0" group="1"/>
  </default>

  <worldbody>
    <!-- drawing only: a light in front of the arm's plane (the base's -y side, 2 m off, 1 m up) -->
    <light pos="0 -2 1" dir="0 1 -0.5"/>
    <!-- the shoulder's origin: xyz = 0, rpy = (pi/2, 0, 0) -->
    <body name="link1" pos="0 0 0" xyaxes="1 0 0 0 0 1">
      <!-- axis z; damping 1.0 N m s/rad; range +-170 deg = +-2.96705972839036 rad (not enforced) -->
      <joint name="shoulder" axis="0 0 1" damping="1.0" range="-2.96705972839036 2.96705972839036"/>
      <!-- m = 7.0 kg, c = (1.98/7, 0, 0) m, I_c = diag(ixx, iyy, izz) kg m^2 -->
      <inertial pos="0.282857142857143 0 0" mass="7.0"
                diaginertia="0.00955833333333333 0.0966011904761905 0.100092857142857"/>
      <!-- drawing only: the bar (b = 0.06 m) and the elbow motor (r = 0.075 m, h = 0.08 m) -->
      <geom type="box" pos="0.18 0 0" size="0.18 0.03 0.03" rgba="0.6 0.6 0.7 1"/>
      <geom type="cylinder" pos="0.36 0 0" size="0.075 0.04" rgba="0.3 0.3 0.3 1"/>

      <!-- the elbow's origin: xyz = (0.36, 0, 0) (l1), rpy = 0 -->
      <body name="link2" pos="0.36 0 0">
        <!-- axis z; damping 0.5 N m s/rad; range +-150 deg = +-2.61799387799359 rad (not enforced) -->
        <joint name="elbow" axis="0 0 1" damping="0.5" range="-2.61799387799359 2.61799387799359"/>
        <!-- m = 3.0 kg, c = (0.64/3, 0, 0) m, I_c = diag(ixx, iyy, izz) kg m^2 -->
        <inertial pos="0.213333333333333 0 0" mass="3.0"
                  diaginertia="0.00147333333333333 0.03519 0.03519"/>
        <!-- drawing only: the bar (b = 0.05 m) and the tool mass (r = 0.04 m) -->
        <geom type="box" pos="0.16 0 0" size="0.16 0.025 0.025" rgba="0.7 0.6 0.6 1"/>
        <geom type="sphere" pos="0.32 0 0" size="0.04" rgba="0.8 0.3 0.3 1"/>
        <!-- the tool frame: l2 = 0.32 m along link2's x axis, massless -->
        <site name="tool" pos="0.32 0 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="shoulder" joint="shoulder" gear="1"/>
    <motor name="elbow" joint="elbow" gear="1"/>
  </actuator>

  <!-- The smooth Coulomb friction f_c tanh(q'/v_c) that MuJoCo has no element for: read by
       the example's mjcb_passive callback (see above). f_c = the URDF's <dynamics friction>
       (N m, per joint); v_c = dcarc's [plant.friction] default (rad/s, per joint). -->
  <custom>
    <numeric name="coulomb_f_c" data="2.0 1.0"/>
    <numeric name="coulomb_v_c" data="0.01 0.01"/>
  </custom>
</mujoco>
