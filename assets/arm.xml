<mujoco model="ppbr_arm">
  <!--
    A 7-DoF arm with the Franka Emika Panda's published kinematics (modified DH:
    d1 = 0.333, d3 = 0.316, a4 = 0.0825, a5 = -0.0825, d5 = 0.384, a7 = 0.088, flange 0.107)
    and joint ranges, built from primitive geoms, with a parallel-jaw gripper.

    Included by scene.xml with <include file="arm.xml"/>; it also loads on its own (the IK
    model). Include it before any other joint or actuator so that the keyframe "home" (arm
    and fingers first in qpos, gripper last in ctrl) lines up with the full scene.

    The compiler and option settings below are global once included: the scene must write
    angles in radians, and whatever it sets in its own <option> after the include wins.
  -->
  <compiler angle="radian" autolimits="true"/>

  <!--
    Settings the friction grasp needs (the scene repeats the first four):
    - timestep 2 ms with elliptic cones and impratio 10: a 0.1 kg cube held by two box pads
      stays in the grasp; with impratio 50 (and no noslip) the pads lost the cube in the
      first lift.
    - noslip_iterations 3: without it the held cube slipped 5.2 mm down the pads (and 3.6 mm
      across them) over a lift, a 0.5 m transport and three 10 cm up-and-down moves; with it,
      1.7 mm and 0.4 mm. The planner's pre-release correction removes the rest. It cost no
      measurable real-time factor here (20.7 vs 20.8 over the same placements).
  -->
  <option timestep="0.002" cone="elliptic" impratio="10" integrator="implicitfast"
          noslip_iterations="3"/>

  <default>
    <default class="arm">
      <joint armature="0.1" damping="1"/>
      <!-- Links collide with blocks and the table (contype 0, conaffinity 1) but never with
           each other: the top-down poses of pick-and-place never fold links onto each other,
           and skipping link pairs keeps the physics fast. -->
      <geom type="capsule" contype="0" conaffinity="1" condim="3" density="1000"
            rgba="0.92 0.92 0.95 1"/>
      <!-- kv = kp/40. A position servo trails a moving target by (kv + damping) / kp times
           its speed: measured on a 0.47 m tool move at 0.25 m/s average, the tool trailed by
           up to 45 mm with kv = kp/10 and 10 mm with kp/40. The planner also leads the target
           by that lag (planner/motion.py), which brings both to 2 mm; kp/40 keeps the
           residual small if the lead is left out. Torque limits are the Panda's. -->
      <position kp="4000" kv="100" forcerange="-87 87"/>
      <default class="wrist">
        <position kp="2000" kv="50" forcerange="-12 12"/>
      </default>
      <default class="hand">
        <geom type="box" rgba="0.2 0.2 0.22 1"/>
        <default class="finger">
          <joint type="slide" axis="0 1 0" range="0 0.04" armature="0.01" damping="5"/>
          <!-- The pads carry the grasp: condim 4 adds torsional friction so the cube does
               not spin about the squeeze axis. -->
          <default class="pad">
            <geom type="box" condim="4" friction="1.2 0.01 0.0001" solref="0.004 1"
                  solimp="0.95 0.99 0.001" rgba="0.15 0.5 0.85 1"/>
          </default>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="arm">
      <geom type="cylinder" size="0.07 0.07" pos="0 0 0.07"/>
      <body name="link1" pos="0 0 0.333" gravcomp="1">
        <joint name="joint1" range="-2.8973 2.8973"/>
        <geom size="0.06" fromto="0 0 -0.19 0 0 -0.03"/>
        <geom size="0.06" fromto="0 -0.06 0 0 0.06 0"/>
        <body name="link2" quat="1 -1 0 0" gravcomp="1">
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom size="0.06" fromto="0 0 0 0 -0.2 0"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0" gravcomp="1">
            <joint name="joint3" range="-2.8973 2.8973"/>
            <geom size="0.055" fromto="0 0 -0.12 0 0 0"/>
            <geom size="0.05" fromto="0 0 0 0.0825 0 0"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0" gravcomp="1">
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom size="0.055" fromto="0 0 -0.05 0 0 0.05"/>
              <geom size="0.05" fromto="0 0 0 -0.0825 0.08 0"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0" gravcomp="1">
                <joint name="joint5" range="-2.8973 2.8973"/>
                <geom size="0.045" fromto="0 0 -0.30 0 0 -0.06"/>
                <body name="link6" quat="1 1 0 0" gravcomp="1">
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom size="0.045" fromto="0 0 -0.05 0 0 0.04"/>
                  <geom size="0.04" fromto="0 0 0 0.088 0 0"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0" gravcomp="1">
                    <joint name="joint7" range="-2.8973 2.8973"/>
                    <geom type="cylinder" size="0.04 0.05" pos="0 0 0.057"/>
                    <!-- The flange is 0.107 along link7's z; the hand is turned -45 deg about
                         it, as on the Panda. -->
                    <body name="gripper_base" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834"
                          childclass="hand" gravcomp="1">
                      <!-- Narrower (3 cm) than a cube across the jaws, so the palm clears
                           a column standing next to the cube being placed. -->
                      <geom name="gripper_palm" size="0.015 0.09 0.03" pos="0 0 0.03"/>
                      <!-- Tool centre point: midway between the pads, z out of the gripper,
                           y along the squeeze direction. It sits 0.135 below the flange (long
                           9 cm fingers) so that the flange clears a column three cubes high
                           next to a cube being set on the table. -->
                      <site name="tcp" pos="0 0 0.135" size="0.005" rgba="1 0 0 1" group="4"/>
                      <body name="finger_left" pos="0 0 0.06" childclass="finger" gravcomp="1">
                        <joint name="finger_left"/>
                        <!-- At joint value q the pad's inner face is at y = q: the jaws open
                             to 8 cm for a 5 cm cube. -->
                        <geom name="finger_left" size="0.01 0.006 0.045" pos="0 0.009 0.045"/>
                        <geom name="finger_left_pad" class="pad" size="0.01 0.0015 0.014"
                              pos="0 0.0015 0.075"/>
                      </body>
                      <body name="finger_right" pos="0 0 0.06" quat="0 0 0 1" childclass="finger"
                            gravcomp="1">
                        <joint name="finger_right"/>
                        <geom name="finger_right" size="0.01 0.006 0.045" pos="0 0.009 0.045"/>
                        <geom name="finger_right_pad" class="pad" size="0.01 0.0015 0.014"
                              pos="0 0.0015 0.075"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- The gripper's length is the mean finger travel: one actuator drives both jaws. -->
    <fixed name="gripper">
      <joint joint="finger_left" coef="0.5"/>
      <joint joint="finger_right" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <joint name="finger_coupling" joint1="finger_left" joint2="finger_right"
           solref="0.005 1" solimp="0.95 0.99 0.001"/>
  </equality>

  <actuator>
    <position name="actuator1" joint="joint1" class="arm" ctrlrange="-2.8973 2.8973"/>
    <position name="actuator2" joint="joint2" class="arm" ctrlrange="-1.7628 1.7628"/>
    <position name="actuator3" joint="joint3" class="arm" ctrlrange="-2.8973 2.8973"/>
    <position name="actuator4" joint="joint4" class="arm" ctrlrange="-3.0718 -0.0698"/>
    <position name="actuator5" joint="joint5" class="wrist" ctrlrange="-2.8973 2.8973"/>
    <position name="actuator6" joint="joint6" class="wrist" ctrlrange="-0.0175 3.7525"/>
    <position name="actuator7" joint="joint7" class="wrist" ctrlrange="-2.8973 2.8973"/>
    <!-- Commanding 0 on a 5 cm cube (contact at 0.025) squeezes with 400 * 0.025 = 10 N on the
         tendon, 5 N per pad: ten times the cube's weight with friction 1.2, well inside
         the force limit so the grip force stays proportional and smooth. -->
    <position name="gripper" tendon="gripper" kp="400" kv="10" ctrlrange="0 0.04"
              forcerange="-40 40"/>
  </actuator>

  <keyframe>
    <!-- Arm over the workspace, tool pointing down, jaws open. -->
    <key name="home" qpos="0 -0.7854 0 -2.3562 0 1.5708 0.7854 0.04 0.04"
         ctrl="0 -0.7854 0 -2.3562 0 1.5708 0.7854 0.04"/>
  </keyframe>
</mujoco>
