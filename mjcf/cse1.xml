<!--
  CyberShip Enterprise I (CSEI), 1:50 tug model of NTNU's Marine Cybernetics Lab.
  Source: Fleischer (2020), Tables 6.2.1 (main dimensions, thruster positions) and A.1 (inertia).

  Frames. MuJoCo's world is z-up with x = North, y = West, z = up (so East is -y).
  The three joints are laid out so that qpos = [x_North, y_East, psi] exactly:
    north: slide along +x (North);  east: slide along -y (East);
    yaw:   hinge about -z, i.e. clockwise seen from above, from North towards East.
  The hull body frame is x forward, y to port, z up (MuJoCo) = x forward, y starboard, z down
  (the thesis' body frame {b}); a body-frame vector [a, b, c] of {b} is [a, -b, -c] here.
  cse1.sim holds this mapping in one place; tests pin its signs.

  Hydrodynamics (added mass, added-mass Coriolis, damping; App. A) are NOT in this file: cse1.sim
  applies them through mjcb_passive. Mass properties here equal Table A.1; cse1.Simulator
  overwrites them from its VesselParams so that the model and the equations never disagree.

  Actuators: the extended thrust vector of App. C, u_e = [VSP1 x, VSP1 y, VSP2 x, VSP2 y, BT y],
  as motors on sites at the thruster positions of Table 6.2.1b; each command is a force in N
  along {b} (x forward, y starboard). Control ranges: see cse1.thrusters.ThrusterLimits.
-->
<mujoco model="cse1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <size memory="1M"/>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="180" elevation="-45"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <map znear="0.01" zfar="500"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.72 0.9" rgb2="0.92 0.95 1.0"
             width="256" height="256"/>
    <texture name="water" type="2d" builtin="checker" rgb1="0.16 0.38 0.58" rgb2="0.18 0.42 0.62"
             width="300" height="300" mark="edge" markrgb="0.3 0.55 0.75"/>
    <!-- one checker square = 3 m, the thesis' grid cell (Table 6.4.1) -->
    <material name="water" texture="water" texrepeat="100 100" reflectance="0"/>
    <material name="hull_red" rgba="0.72 0.12 0.10 1"/>
    <material name="hull_black" rgba="0.08 0.08 0.09 1"/>
    <material name="deck" rgba="0.55 0.50 0.42 1"/>
    <material name="white" rgba="0.94 0.94 0.92 1"/>
    <material name="window" rgba="0.10 0.18 0.25 1"/>
    <material name="funnel" rgba="0.85 0.55 0.10 1"/>
    <material name="thruster" rgba="0.25 0.25 0.28 1"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 50" dir="0.2 -0.2 -1" diffuse="0.7 0.7 0.7"
           specular="0.2 0.2 0.2" castshadow="false"/>
    <!-- water surface z = 0; 600 m x 600 m (texrepeat 100 -> 6 m checker, 3 m squares) -->
    <geom name="water" type="plane" size="300 300 0.1" pos="0 0 0" material="water"
          contype="0" conaffinity="0"/>
    <!-- chart view: North up, East right, over the thesis' 42 m x 42 m workspace -->
    <camera name="top" pos="21 -21 62" xyaxes="0 -1 0 1 0 0" fovy="45"/>

    <body name="hull" pos="0 0 0">
      <joint name="north" type="slide" axis="1 0 0"/>
      <joint name="east" type="slide" axis="0 -1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 -1"/>
      <!-- Table A.1: m = 14.11 kg, CG at x_g = 0.0375 m, I_z = 1.760 kg m^2 about CO, so
           1.760 - 14.11 * 0.0375^2 = 1.740158 kg m^2 about the CG. Roll and pitch have no joints;
           their inertias only need to be valid (cse1.Simulator sets the same values). -->
      <inertial pos="0.0375 0 0" mass="14.11" diaginertia="0.43503945 1.74015781 1.74015781"/>

      <!-- chase camera: behind and above the boat, looking forward -->
      <camera name="chase" pos="-2.4 0 1.1" xyaxes="0 -1 0 0.45 0 0.89" fovy="50"/>

      <!-- hull of primitives: L = 1.105 m overall (x from -0.5525 to 0.5525), B = 0.248 m over the
           fender band (hull 0.24 m below it) -->
      <geom name="hull_mid" type="box" size="0.36425 0.12 0.06" pos="-0.06425 0 0.0"
            material="hull_red" contype="0" conaffinity="0"/>
      <geom name="hull_bow" type="ellipsoid" size="0.2485 0.12 0.06" pos="0.30 0 0.0"
            material="hull_red" contype="0" conaffinity="0"/>
      <geom name="hull_stern" type="cylinder" size="0.12 0.06" pos="-0.4285 0 0.0"
            material="hull_red" contype="0" conaffinity="0"/>
      <!-- black fender band along the sheer line -->
      <geom name="fender_mid" type="box" size="0.36425 0.124 0.012" pos="-0.06425 0 0.062"
            material="hull_black" contype="0" conaffinity="0"/>
      <geom name="fender_bow" type="ellipsoid" size="0.2525 0.124 0.012" pos="0.30 0 0.062"
            material="hull_black" contype="0" conaffinity="0"/>
      <geom name="fender_stern" type="cylinder" size="0.124 0.012" pos="-0.4285 0 0.062"
            material="hull_black" contype="0" conaffinity="0"/>
      <geom name="deck" type="box" size="0.40 0.112 0.004" pos="-0.09 0 0.072"
            material="deck" contype="0" conaffinity="0"/>
      <geom name="deck_bow" type="ellipsoid" size="0.235 0.112 0.004" pos="0.30 0 0.072"
            material="deck" contype="0" conaffinity="0"/>
      <geom name="deck_stern" type="cylinder" size="0.112 0.004" pos="-0.4285 0 0.072"
            material="deck" contype="0" conaffinity="0"/>
      <!-- superstructure: wheelhouse forward of midship, deckhouse, funnel -->
      <geom name="deckhouse" type="box" size="0.17 0.085 0.035" pos="0.02 0 0.111"
            material="white" contype="0" conaffinity="0"/>
      <geom name="wheelhouse" type="box" size="0.07 0.075 0.04" pos="0.12 0 0.186"
            material="white" contype="0" conaffinity="0"/>
      <geom name="windows" type="box" size="0.072 0.077 0.012" pos="0.12 0 0.203"
            material="window" contype="0" conaffinity="0"/>
      <geom name="funnel" type="cylinder" size="0.032 0.06" pos="-0.10 0 0.198"
            material="funnel" contype="0" conaffinity="0"/>
      <!-- towing bitt aft -->
      <geom name="bitt" type="cylinder" size="0.018 0.03" pos="-0.36 0 0.103"
            material="hull_black" contype="0" conaffinity="0"/>
      <!-- thruster hardware below the hull (visual only) -->
      <geom name="vsp1_disc" type="cylinder" size="0.045 0.012" pos="-0.4574 0.055 -0.062"
            material="thruster" contype="0" conaffinity="0"/>
      <geom name="vsp2_disc" type="cylinder" size="0.045 0.012" pos="-0.4574 -0.055 -0.062"
            material="thruster" contype="0" conaffinity="0"/>
      <geom name="bt_tunnel" type="cylinder" size="0.02 0.118" pos="0.3875 0 -0.02"
            quat="0.70710678 0.70710678 0 0" material="thruster" contype="0" conaffinity="0"/>

      <!-- thruster sites, Table 6.2.1b in {b}: VSP1 (-0.4574, -0.055), VSP2 (-0.4574, 0.055),
           BT (0.3875, 0); y flips sign in MuJoCo's body frame (y to port). Site group 4 is
           hidden in renders by default. -->
      <site name="vsp1" pos="-0.4574 0.055 -0.05" size="0.01" rgba="0.2 0.8 0.2 1" group="4"/>
      <site name="vsp2" pos="-0.4574 -0.055 -0.05" size="0.01" rgba="0.8 0.2 0.2 1" group="4"/>
      <site name="bt" pos="0.3875 0 -0.02" size="0.01" rgba="0.9 0.9 0.2 1" group="4"/>
    </body>
  </worldbody>

  <!-- u_e of App. C. Gear rows are in the site (= MuJoCo body) frame: +x forward, +y port, so a
       starboard force in {b} has gear y = -1. Control ranges [N] are the defaults of
       cse1.thrusters.ThrusterLimits and are overwritten from it by cse1.Simulator. -->
  <actuator>
    <motor name="vsp1_x" site="vsp1" gear="1 0 0 0 0 0" ctrlrange="-1.03 1.03"/>
    <motor name="vsp1_y" site="vsp1" gear="0 -1 0 0 0 0" ctrlrange="-1.03 1.03"/>
    <motor name="vsp2_x" site="vsp2" gear="1 0 0 0 0 0" ctrlrange="-1.03 1.03"/>
    <motor name="vsp2_y" site="vsp2" gear="0 -1 0 0 0 0" ctrlrange="-1.03 1.03"/>
    <motor name="bt_y" site="bt" gear="0 -1 0 0 0 0" ctrlrange="-2.629 2.629"/>
  </actuator>
</mujoco>
