<!-- moeps' planar 5-link reacher (SVSL App. C.4, Di-SkilL App. C.2; fancy_gym's 5-link variant of gym's Reacher).
     Our own model, built from capsules; embedded into the library at build time by cmake/embed_mjcf.cmake.

     Kinematics: five equal links of 0.1 m (total reach 0.5 m) in the horizontal x-y plane, base at the origin,
     hinge joints about +z. qpos = 0 is the arm straight along +x. Gravity is along -z, i.e. perpendicular to the
     plane of motion, so the bias forces (qfrc_bias) are Coriolis/centrifugal terms only.
     Joints: joint0 (base) is unlimited; joint1..joint4 are limited to [-3, 3] rad (gym's reacher value), so the
     arm cannot fold back onto itself. damping 1 N m s/rad and armature 1 kg m^2 per joint (gym's values): the
     armature dominates the links' own inertia (capsules of radius 0.01 m, density 1000 kg/m^3, ~0.035 kg each),
     which keeps the dynamics well conditioned at the 0.01 s timestep.
     Actuators: one motor per joint, gear 200, ctrlrange [-1, 1] (gym's values): the action a = ctrl is in
     [-1, 1] (that is the a of the rewards' sum a_i^2) and the joint torque is 200 a N m, i.e. the torque limits
     are +-200 N m.
     Contacts: disabled (contype = conaffinity = 0 everywhere), as in gym/fancy_gym's reacher; the rewards
     have no collision term.
     Timestep 0.01 s, semi-implicit Euler (joint damping integrated implicitly). The tasks use a frame skip of 2
     (control period 0.02 s; 200 control steps = 4 s), as gym/fancy_gym (gym uses RK4; we use Euler, see
     rollouts/reacher5.h).
     Sites: "tip" at the end of the last link; "goal" on the mocap body "goal" (the target marker; the tasks move
     it to the context, it has no degrees of freedom and no collision). -->
<mujoco model="reacher5">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.01" integrator="Euler" gravity="0 0 -9.81"/>
  <default>
    <joint type="hinge" axis="0 0 1" armature="1" damping="1"/>
    <geom type="capsule" size="0.01" density="1000" contype="0" conaffinity="0" rgba="0.7 0.7 0 1"/>
    <motor gear="200" ctrlrange="-1 1" ctrllimited="true"/>
  </default>
  <worldbody>
    <geom name="ground" type="plane" pos="0 0 -0.02" size="0.6 0.6 0.01" rgba="0.9 0.9 0.9 1"/>
    <geom name="base" type="cylinder" fromto="0 0 -0.011 0 0 0.011" size="0.011" rgba="0.9 0.4 0.6 1"/>
    <body name="link0" pos="0 0 0">
      <joint name="joint0"/>
      <geom name="link0" fromto="0 0 0 0.1 0 0"/>
      <body name="link1" pos="0.1 0 0">
        <joint name="joint1" range="-3 3"/>
        <geom name="link1" fromto="0 0 0 0.1 0 0"/>
        <body name="link2" pos="0.1 0 0">
          <joint name="joint2" range="-3 3"/>
          <geom name="link2" fromto="0 0 0 0.1 0 0"/>
          <body name="link3" pos="0.1 0 0">
            <joint name="joint3" range="-3 3"/>
            <geom name="link3" fromto="0 0 0 0.1 0 0"/>
            <body name="link4" pos="0.1 0 0">
              <joint name="joint4" range="-3 3"/>
              <geom name="link4" fromto="0 0 0 0.1 0 0"/>
              <site name="tip" pos="0.1 0 0" size="0.012" rgba="0 0.8 0.8 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="goal" mocap="true" pos="0.3 0.2 0">
      <site name="goal" size="0.02" rgba="0.9 0.2 0.2 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor0" joint="joint0"/>
    <motor name="motor1" joint="joint1"/>
    <motor name="motor2" joint="joint2"/>
    <motor name="motor3" joint="joint3"/>
    <motor name="motor4" joint="joint4"/>
  </actuator>
</mujoco>
