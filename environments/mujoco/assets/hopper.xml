<!-- Hopper-v4/-v5: a planar one-legged hopper (torso, thigh, leg, foot) on a plane.
     Written for Athletes from the physical facts of Gymnasium's model (shared fact sheet §6), in
     local coordinates. Standing, the torso spans heights 1.45..1.05 m, the thigh 1.05..0.6, the
     leg 0.6..0.1 and the foot lies along x from -0.13 to 0.26 at height 0.1; the hinges sit at
     the tops of the thigh, leg and foot (the foot's at its heel-side end, x = 0). The root is two
     slides (x, z; z's reference is 1.25, so qpos[1] is the torso's height) and a pitch hinge, all
     free of damping and armature; the three actuated hinges have damping 1, armature 1 and the
     ranges [-150°, 0], [-150°, 0], [-45°, 45°], driven by 200:1 motors clamped to ±1.
     Contacts: capsules with condim 1 (the floor's condim 3 makes foot-floor contacts frictional),
     margin 0.001, solimp 0.8 0.8 0.01, solref 0.02 1; friction 0.9, the foot 2, the floor 1.
     RK4 at 0.002 s. Masses follow from the geoms at density 1000. -->
<mujoco model="hopper">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <!-- Room for far more constraints than the hopper meets (measured over 400k random steps: at
       most 3 contacts and 13 constraint rows) instead of MuJoCo's default arena: 3.2 MB per
       simulation, all of it cleared by every mj_resetData (measured: 36 µs a reset; 0.6 MB and
       13 µs with this; the dynamics are the same). MuJoCo warns if it ever fills. -->
  <size njmax="200" nconmax="50"/>
  <visual>
    <map znear="0.02"/>
  </visual>
  <!-- Looks only (athletes render): a sky and a checkered floor, so the hopper's progress shows. -->
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1=".4 .5 .6" rgb2="0 0 0" width="100" height="100"/>
    <texture name="checker" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.8 0.8 0.8" width="100" height="100"/>
    <material name="floor" texture="checker" texrepeat="60 60" reflectance="0.2"/>
  </asset>

  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="1" conaffinity="1" condim="1" margin="0.001" solimp=".8 .8 .01" solref=".02 1" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>

  <worldbody>
    <light name="sun" cutoff="100" diffuse="1 1 1" dir="0 0 -1.3" directional="true" exponent="1" pos="0 0 1.3" specular=".1 .1 .1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="20 20 .125" condim="3" material="floor" rgba="1 1 1 1"/>
    <body name="torso" pos="0 0 1.25">
      <camera name="track" mode="trackcom" pos="0 -3 -0.25" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" type="slide" axis="1 0 0" pos="0 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" pos="0 0 0" ref="1.25" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" pos="0 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <geom name="torso_geom" type="capsule" fromto="0 0 0.2 0 0 -0.2" size="0.05" friction="0.9"/>
      <body name="thigh" pos="0 0 -0.2">
        <joint name="thigh_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
        <geom name="thigh_geom" type="capsule" fromto="0 0 0 0 0 -0.45" size="0.05" friction="0.9"/>
        <body name="leg" pos="0 0 -0.7">
          <joint name="leg_joint" type="hinge" axis="0 -1 0" pos="0 0 0.25" range="-150 0"/>
          <geom name="leg_geom" type="capsule" fromto="0 0 0.25 0 0 -0.25" size="0.04" friction="0.9"/>
          <body name="foot" pos="0.13 0 -0.25">
            <joint name="foot_joint" type="hinge" axis="0 -1 0" pos="-0.13 0 0" range="-45 45"/>
            <geom name="foot_geom" type="capsule" fromto="-0.26 0 0 0.13 0 0" size="0.06" friction="2.0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="thigh" joint="thigh_joint" gear="200"/>
    <motor name="leg" joint="leg_joint" gear="200"/>
    <motor name="foot" joint="foot_joint" gear="200"/>
  </actuator>
</mujoco>
