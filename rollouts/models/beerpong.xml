<!-- moeps' beer-pong scene (SVSL Sec. 4.2 and App. C.2): a 7-DoF Barrett WAM standing on a pedestal throws a ball
     into a cup on a table. Our own model; embedded into the library at build time by cmake/embed_mjcf.cmake.

     World frame: z up, ground plane at z = 0; the robot's base is at the origin and it faces -y, where the table,
     the cup and the wall are.

     Robot. Seven hinge joints, each about the local z axis of its link, all limited, damping 0.07 N m s/rad and
     frictionloss 0.001 N m (no armature). Link frames (pos/quat in the parent), joint ranges and the inertial of
     every link (mass, centre of mass, principal inertia and its orientation) are the published WAM beer-pong
     values, written out explicitly below. The WAM has no hand here: the site "ball_site" 0.035 m in front of the
     palm flange (palm frame +z) is where the ball is held while it is carried.
     Joint order (qpos[0..6]): base_yaw_joint, shoulder_pitch_joint, shoulder_yaw_joint, elbow_pitch_joint,
     wrist_yaw_joint, wrist_pitch_joint, palm_yaw_joint; qpos[7..9] are the ball's world x, y, z.
     At q = 0 the arm points straight up and the ball site is at (0, 0, 1.889): 0.6 (pedestal) + 0.16 + 0.184
     (shoulder) + 0.505 + 0.045 (upper arm to elbow) + 0.3 (forearm) + 0.06 (wrist to flange) + 0.035.

     APPROXIMATION (link collision shapes). The original link collision shapes are convex meshes that are not
     ours. Each link gets primitives instead, sized from the link-frame offsets above and the WAM's outer
     dimensions (arm tubes about 0.1 m, forearm and wrist about 0.08-0.09 m across):
       base_link            cylinder r 0.1 over the first 0.1 m above the mounting plane
       shoulder_yaw_link    capsule r 0.09 around the yaw axis, 0.03-0.31 m above the mounting plane
       shoulder_pitch_link  capsule r 0.07 along the shoulder-pitch axis (+-0.07 m)
       upper_arm_link       capsule r 0.05 from 0.075 m beyond the shoulder axis to the elbow frame
       forearm_link         capsule r 0.05 along the elbow axis (+-0.05 m) and a tube r 0.04 on the
                            forearm's line, 0.06-0.22 m from the elbow
       wrist_yaw_link       capsule r 0.045 on the forearm's line, 0.185-0.315 m from the elbow
       wrist_pitch_link     capsule r 0.04 from the wrist-pitch axis 0.03 m towards the flange
       wrist_palm_link      flange disk r 0.04, 0.01 m thick, just behind the palm frame
     They are used only for contacts with the ball, the pedestal, the table, the wall, the cup and the ground;
     their masses come from the explicit inertials, not from these shapes. Note: no point of these shapes gets
     farther than 1 m from the base's vertical axis in any joint configuration, while the table's edge is
     1.25 m away, so with this model the arm cannot touch the table, the contact box, the wall or the cup.
     Collision classes: every link geom has contype 0 / conaffinity 1, every scene geom and the ball contype 1 /
     conaffinity 1, so links never collide with each other but collide with everything else. Contacts of the
     ball with the palm, wrist-pitch and wrist-yaw links are excluded: the carried ball sits right at the flange
     and would otherwise be pushed by it.

     Scene. Pedestal box 0.2 x 0.2 x 0.6 m under the base. Table: box centred (0, -1.85, 0.4025), half sizes
     (0.4, 0.6, 0.4) (top at 0.8025), and an overlapping box "table_contact_geom" half (0.4, 0.6, 0.1) centred
     0.31 m higher (top at 0.8125): it is the geom the rewards use for "table contact". Wall: box centred
     (0, -2.45, 1.1), half (0.4, 0.04, 1.1). Table, contact box and wall: solimp (0.999, 0.999, 0.001) and solref
     (-10000, -100), i.e. MuJoCo's direct form (stiffness, damping) given as negative numbers.
     Cup: the mocap body "cup"; the task places it at (c_x, c_y, 0.84) for the context c = (c_x, c_y) (a mocap
     body is static but can be moved per simulation state, so one loaded model serves every context). The cup's
     vertical axis is 0.132 m behind the context point, at (c_x, c_y - 0.132).
     APPROXIMATION (cup). The original cup is a set of meshes. Ours: 16 box staves forming a ring with inner radius
     0.071 m (the flat inner faces; 0.0724 m at the corners) and outer radius 0.081 m, from z 0.76 up to the rim at
     z 0.946; a solid base cylinder r 0.08 over z 0.76-0.85; and the floor disk "cup_base_table_contact", a
     cylinder r 0.07 over z 0.845-0.865 whose top is the cup floor (a ball resting on it has its centre near 0.89).
     The original walls reach down to z 0.12, inside the table, where nothing can touch them; ours stop at 0.76.
     Cup geoms have priority 1 and solref (-10000, -100); their friction and solimp are MuJoCo's defaults. The
     cup's inertial (10.132 kg) is kept for completeness; a mocap body's inertia has no effect.
     Sites: "cup_goal_table" at the rim centre (0, -0.1337, 0.11) and "cup_goal_final_table" at the cup floor
     (0, -0.1337, 0.025) in the cup frame, i.e. z 0.95 and 0.865 in the world.
     Ball: sphere r 0.025, mass 0.1, on three slide joints ball_x, ball_y, ball_z (no rotation); each joint's ref
     equals the body's position component, so qpos[7..9] are the ball's world coordinates. condim 4, friction
     (0.1, 0.1, 0.1), solimp (0.9, 0.95, 0.001, 0.5, 2), solref (-10000, -10), priority 1, so its parameters win
     against the table and the wall. With the cup, which has the same priority, MuJoCo 2.2 combines them: for
     solref in the direct (negative) form it takes the element-wise minimum, i.e. (-10000, -100), the cup's
     stronger damping; friction is the element-wise maximum, so sliding friction 1 (the cup's default).

     Simulator options. From the source: timestep 0.005 s, Euler integration, one physics step per control step,
     njmax 500, nconmax 100, gravity (0, 0, -9.81). Everything else is pinned by us to the MuJoCo 2.0 defaults
     the source ran with (MuJoCo 2.2 has the same defaults, but writing them out keeps later versions from
     changing the physics silently): Newton solver, pyramidal friction cones, 100 solver iterations, tolerance
     1e-8, dense constraint Jacobian (what "auto" picks for this few degrees of freedom), impratio 1, no noslip
     iterations, MPR convex collision with 50 iterations and tolerance 1e-6, collision "all", no medium (density
     and viscosity 0, no wind), warm start on, parent filtering on, multi-point convex collision off (a flag MuJoCo 2.0
     did not have; off by default). Offscreen buffer 640 x 480 for headless rendering;
     fixed cameras "side" and "overview".
     The compiler settings are pinned too (no fusing of static bodies, no inertia balancing or mass bounds), so
     the compiled masses and inertias are exactly the stated ones. Engine changes that are not options (e.g. in
     the collision functions) cannot be pinned from the model.

     Keyframe "start": the arm at the throwing start pose q_start = (0, 1.35, 0, 1.18, 0, -0.786, -1.59) with the
     ball at the ball site of that pose, (0, -0.849176, 0.784391); no contact is active in that state. The model's
     default qpos (mj_resetData) has the arm straight up and the ball at that same point, no longer in the hand. -->
<mujoco model="beerpong">
  <compiler angle="radian" inertiafromgeom="auto" autolimits="false" fusestatic="false" balanceinertia="false"
            boundmass="0" boundinertia="0" settotalmass="-1"/>
  <option timestep="0.005" integrator="Euler" gravity="0 0 -9.81" solver="Newton" cone="pyramidal"
          iterations="100" tolerance="1e-8" jacobian="dense" impratio="1" noslip_iterations="0"
          noslip_tolerance="1e-6" mpr_iterations="50" mpr_tolerance="1e-6" collision="all" density="0"
          viscosity="0" wind="0 0 0">
    <flag constraint="enable" equality="enable" frictionloss="enable" limit="enable" contact="enable"
          passive="enable" gravity="enable" clampctrl="enable" warmstart="enable" filterparent="enable"
          actuation="enable" refsafe="enable" override="disable" multiccd="disable"/>
  </option>
  <size njmax="500" nconmax="100"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>

  <default>
    <default class="wam">
      <joint type="hinge" axis="0 0 1" limited="true" damping="0.07" frictionloss="0.001" armature="0"/>
      <!-- link collision shapes: collide with the scene and the ball, never with other links -->
      <geom contype="0" conaffinity="1" group="1" rgba="0.75 0.75 0.78 1"/>
    </default>
    <default class="scene">
      <geom contype="1" conaffinity="1" solimp="0.999 0.999 0.001" solref="-10000 -100"/>
    </default>
    <default class="cup">
      <geom contype="1" conaffinity="1" priority="1" solref="-10000 -100" solimp="0.9 0.95 0.001 0.5 2"
            rgba="0.85 0.15 0.15 1"/>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 -1 4" dir="0 0 -1" directional="true" diffuse="0.7 0.7 0.7"/>
    <camera name="side" pos="2.6 -0.9 1.7" xyaxes="-0.0384 0.9993 0 -0.2596 -0.0100 0.9657"/>
    <camera name="overview" pos="1.9 -2.4 2.4" xyaxes="0.5647 0.8253 0 -0.4505 0.3083 0.8378"/>
    <geom name="ground" type="plane" size="3 3 0.1" contype="1" conaffinity="1" rgba="0.85 0.85 0.85 1"/>
    <geom name="table_robot" type="box" size="0.1 0.1 0.3" pos="0 0 0.3025" contype="1" conaffinity="1"
          rgba="0.3 0.3 0.3 1"/>

    <!-- ================================================================= robot (published WAM frames) -->
    <body name="base_link" childclass="wam" pos="0 0 0.6">
      <inertial pos="6.93764e-06 0.0542887 0.076438" mass="27.5544" diaginertia="0.432537 0.318732 0.219528"
                quat="0.496481 0.503509 -0.503703 0.496255"/>
      <geom name="base_link_col" type="cylinder" size="0.1 0.05" pos="0 0 0.05"/>
      <body name="shoulder_yaw_link" pos="0 0 0.16" quat="0.707107 0 0 -0.707107">
        <inertial pos="-0.00443422 -0.00066489 -0.12189" mass="10.7677" diaginertia="0.507411 0.462983 0.113271"
                  quat="0.999995 0.000984795 0.00270132 0.00136071"/>
        <joint name="base_yaw_joint" range="-2.6 2.6"/>
        <geom name="shoulder_yaw_link_col" type="capsule" size="0.09" fromto="0 0 -0.04 0 0 0.06"/>
        <body name="shoulder_pitch_link" pos="0 0 0.184" quat="0.707107 -0.707107 0 0">
          <inertial pos="-0.00236983 -0.0154211 0.0310561" mass="3.87494"
                    diaginertia="0.0214207 0.0167101 0.0126465" quat="0.961781 -0.272983 0.0167269 0.0133385"/>
          <joint name="shoulder_pitch_joint" range="-1.985 1.985"/>
          <geom name="shoulder_pitch_link_col" type="capsule" size="0.07" fromto="0 0 -0.07 0 0 0.07"/>
          <body name="upper_arm_link" pos="0 -0.505 0" quat="0.707107 0.707107 0 0">
            <inertial pos="-0.0382586 3.309e-05 -0.207508" mass="1.80228"
                      diaginertia="0.0665697 0.0634285 0.00622701" quat="0.705455 0.0381914 0.0383402 0.706686"/>
            <joint name="shoulder_yaw_joint" range="-2.8 2.8"/>
            <geom name="upper_arm_link_col" type="capsule" size="0.05" fromto="0 0 -0.43 0 0 0"/>
            <body name="forearm_link" pos="0.045 0 0.045" quat="0.707107 -0.707107 0 0">
              <inertial pos="0.00498512 -0.132717 -0.00022942" mass="2.40017"
                        diaginertia="0.0196896 0.0152225 0.00749914" quat="0.546303 0.447151 -0.548676 0.447842"/>
              <joint name="elbow_pitch_joint" range="-0.9 3.14159"/>
              <geom name="forearm_link_elbow_col" type="capsule" size="0.05" fromto="0 0 -0.05 0 0 0.05"/>
              <geom name="forearm_link_col" type="capsule" size="0.04" fromto="-0.045 -0.06 0 -0.045 -0.22 0"/>
              <body name="wrist_yaw_link" pos="-0.045 0 0" quat="0.707107 0.707107 0 0">
                <inertial pos="8.921e-05 0.00435824 -0.00511217" mass="0.12376"
                          diaginertia="0.0112011 0.0111887 7.58188e-05"
                          quat="0.708528 -0.000120667 0.000107481 0.705683"/>
                <joint name="wrist_yaw_joint" range="-4.55 1.25"/>
                <geom name="wrist_yaw_link_col" type="capsule" size="0.045" fromto="0 0 0.23 0 0 0.27"/>
                <body name="wrist_pitch_link" pos="0 0 0.3" quat="0.707107 -0.707107 0 0">
                  <inertial pos="-0.00012262 -0.0246834 -0.0170319" mass="0.417974"
                            diaginertia="0.000555166 0.000463174 0.00023407"
                            quat="0.994687 -0.102891 0.000824211 -0.00336105"/>
                  <joint name="wrist_pitch_joint" range="-1.5707 1.5707"/>
                  <geom name="wrist_pitch_link_col" type="capsule" size="0.04" fromto="0 0 0 0 -0.03 0"/>
                  <body name="wrist_palm_link" pos="0 -0.06 0" quat="0.707107 0.707107 0 0">
                    <inertial pos="-7.974e-05 -0.00323552 -0.00016313" mass="0.0686475"
                              diaginertia="7.408e-05 3.81466e-05 3.76434e-05"
                              quat="0.594752 0.382453 0.382453 0.594752"/>
                    <joint name="palm_yaw_joint" range="-2.7 2.7"/>
                    <geom name="wrist_palm_link_col" type="cylinder" size="0.04 0.005" pos="0 0 -0.005"/>
                    <site name="ball_site" pos="0 0 0.035" size="0.01" rgba="0 0.8 0.8 1"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <!-- ================================================================= table, wall -->
    <geom name="table" class="scene" type="box" size="0.4 0.6 0.4" pos="0 -1.85 0.4025" rgba="0.2 0.35 0.6 1"/>
    <!-- the table-contact box, 0.31 m above the table's centre -->
    <geom name="table_contact_geom" class="scene" type="box" size="0.4 0.6 0.1" pos="0 -1.85 0.7125"
          rgba="0.2 0.35 0.6 1"/>
    <geom name="wall" class="scene" type="box" size="0.4 0.04 1.1" pos="0 -2.45 1.1" rgba="0.6 0.6 0.55 1"/>

    <!-- ================================================================= cup (mocap: placed by the context) -->
    <body name="cup" mocap="true" pos="0 -1.7 0.84">
      <inertial pos="0 -0.132 0" mass="10.132" diaginertia="0.1 0.1 0.1"/>
      <!-- 16 staves: box i at angle a_i = 2 pi i / 16 about the cup axis (0, -0.132), centre radius 0.076,
           radial half-thickness 0.005, tangential half-width 0.081 tan(pi/16) = 0.0161119 (outer corners of
           neighbours meet), half-height 0.093 around z 0.013 (world 0.76-0.946) -->
      <geom name="cup_wall_00" class="cup" type="box" size="0.005 0.01611190 0.093" pos="0.0760000000 -0.1320000000 0.013" euler="0 0 0.000000000000"/>
      <geom name="cup_wall_01" class="cup" type="box" size="0.005 0.01611190 0.093" pos="0.0702148445 -0.1029160591 0.013" euler="0 0 0.392699081699"/>
      <geom name="cup_wall_02" class="cup" type="box" size="0.005 0.01611190 0.093" pos="0.0537401154 -0.0782598846 0.013" euler="0 0 0.785398163397"/>
      <geom name="cup_wall_03" class="cup" type="box" size="0.005 0.01611190 0.093" pos="0.0290839409 -0.0617851555 0.013" euler="0 0 1.178097245096"/>
      <geom name="cup_wall_04" class="cup" type="box" size="0.005 0.01611190 0.093" pos="0.0000000000 -0.0560000000 0.013" euler="0 0 1.570796326795"/>
      <geom name="cup_wall_05" class="cup" type="box" size="0.005 0.01611190 0.093" pos="-0.0290839409 -0.0617851555 0.013" euler="0 0 1.963495408494"/>
      <geom name="cup_wall_06" class="cup" type="box" size="0.005 0.01611190 0.093" pos="-0.0537401154 -0.0782598846 0.013" euler="0 0 2.356194490192"/>
      <geom name="cup_wall_07" class="cup" type="box" size="0.005 0.01611190 0.093" pos="-0.0702148445 -0.1029160591 0.013" euler="0 0 2.748893571891"/>
      <geom name="cup_wall_08" class="cup" type="box" size="0.005 0.01611190 0.093" pos="-0.0760000000 -0.1320000000 0.013" euler="0 0 3.141592653590"/>
      <geom name="cup_wall_09" class="cup" type="box" size="0.005 0.01611190 0.093" pos="-0.0702148445 -0.1610839409 0.013" euler="0 0 3.534291735289"/>
      <geom name="cup_wall_10" class="cup" type="box" size="0.005 0.01611190 0.093" pos="-0.0537401154 -0.1857401154 0.013" euler="0 0 3.926990816987"/>
      <geom name="cup_wall_11" class="cup" type="box" size="0.005 0.01611190 0.093" pos="-0.0290839409 -0.2022148445 0.013" euler="0 0 4.319689898686"/>
      <geom name="cup_wall_12" class="cup" type="box" size="0.005 0.01611190 0.093" pos="0.0000000000 -0.2080000000 0.013" euler="0 0 4.712388980385"/>
      <geom name="cup_wall_13" class="cup" type="box" size="0.005 0.01611190 0.093" pos="0.0290839409 -0.2022148445 0.013" euler="0 0 5.105088062083"/>
      <geom name="cup_wall_14" class="cup" type="box" size="0.005 0.01611190 0.093" pos="0.0537401154 -0.1857401154 0.013" euler="0 0 5.497787143782"/>
      <geom name="cup_wall_15" class="cup" type="box" size="0.005 0.01611190 0.093" pos="0.0702148445 -0.1610839409 0.013" euler="0 0 5.890486225481"/>
      <!-- solid base, world z 0.76-0.85 -->
      <geom name="cup_base" class="cup" type="cylinder" size="0.08 0.045" pos="0 -0.132 -0.035"/>
      <!-- floor disk, world z 0.845-0.865: "ball in the cup" means touching this geom -->
      <geom name="cup_base_table_contact" class="cup" type="cylinder" size="0.07 0.01" pos="0 -0.132 0.015"
            rgba="0.95 0.6 0.6 1"/>
      <site name="cup_goal_table" pos="0 -0.1337 0.11" size="0.01" rgba="0 0.8 0 1"/>
      <site name="cup_goal_final_table" pos="0 -0.1337 0.025" size="0.01" rgba="0 0.8 0 1"/>
    </body>

    <!-- ================================================================= ball (qpos = world position) -->
    <body name="ball" pos="0 -0.849176 0.784391">
      <joint name="ball_x" type="slide" axis="1 0 0" ref="0" limited="false" damping="0"/>
      <joint name="ball_y" type="slide" axis="0 1 0" ref="-0.849176" limited="false" damping="0"/>
      <joint name="ball_z" type="slide" axis="0 0 1" ref="0.784391" limited="false" damping="0"/>
      <geom name="ball_geom" type="sphere" size="0.025" mass="0.1" contype="1" conaffinity="1" condim="4"
            friction="0.1 0.1 0.1" solimp="0.9 0.95 0.001 0.5 2" solref="-10000 -10" priority="1"
            rgba="1 0.5 0 1"/>
    </body>
  </worldbody>

  <contact>
    <exclude body1="ball" body2="wrist_palm_link"/>
    <exclude body1="ball" body2="wrist_pitch_link"/>
    <exclude body1="ball" body2="wrist_yaw_link"/>
  </contact>

  <keyframe>
    <key name="start" qpos="0 1.35 0 1.18 0 -0.786 -1.59 0 -0.849176 0.784391"/>
  </keyframe>
</mujoco>
