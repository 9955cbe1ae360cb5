<!-- InvertedPendulum-v4/-v5: a cart on a rail with a hinged pole, pushed by a motor.
     Written for Athletes from the physical facts of Gymnasium's model (shared fact sheet §6):
     a 0.1 m-radius capsule cart (10.472 kg at density 1000) sliding on x within ±1 m, a capsule
     pole of radius 0.049 from the hinge to (0.001, 0, 0.6) (5.0186 kg; it leans 1 mm at the tip),
     both joints damped with 1 N·s/m and without armature, no collisions (only the joint limits act),
     a 100:1 motor on the slider clamped to ±3, RK4 at 0.02 s. -->
<mujoco model="inverted_pendulum">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.81"/>
  <!-- Room for the constraints this model can have (two joint limits; no contacts) instead of
       MuJoCo's default arena: 3 MB per simulation, all of it cleared by every mj_resetData
       (measured: 31 µs a reset, 0.09 MB and 1.5 µs with this; the dynamics are the same). -->
  <size njmax="20" nconmax="10"/>

  <default>
    <joint damping="1" armature="0" limited="true"/>
    <!-- contype 0 everywhere: nothing collides; the pole's stop is its joint limit. -->
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0 1"/>
  </default>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <camera name="side" pos="0 -3 0.3" xyaxes="1 0 0 0 0 1"/>
    <!-- The rail: drawn only (world geoms carry no mass). -->
    <geom name="rail" type="capsule" fromto="-1 0 0 1 0 0" size="0.02" rgba="0.3 0.3 0.7 1"/>
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0" pos="0 0 0" range="-1 1"/>
      <geom name="cart" type="capsule" fromto="-0.1 0 0 0.1 0 0" size="0.1"/>
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0" pos="0 0 0" range="-90 90"/>
        <geom name="cpole" type="capsule" fromto="0 0 0 0.001 0 0.6" size="0.049" rgba="0 0.7 0.7 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="slide" joint="slider" gear="100" ctrllimited="true" ctrlrange="-3 3"/>
  </actuator>
</mujoco>
