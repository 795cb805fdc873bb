<mujoco model="ppbr_jaws">
  <!--
    The parallel-jaw gripper: a palm and two 9 cm fingers with box pads, one position actuator
    on a tendon that averages the two finger slides. It grasps by friction only.

    Attached at the arm's flange site by sim/scene.py (World.load(gripper="jaws"), the
    default); it also loads on its own, fixed to the world. Physics options are the scene's:
    the friction grasp wants what scene.xml sets (3 ms, elliptic cones, impratio 10,
    noslip_iterations 3; measurements there).
  -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="hand">
      <joint armature="0.1" damping="1"/>
      <geom type="box" contype="0" conaffinity="1" condim="3" density="1000"
            rgba="0.2 0.2 0.22 1"/>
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

  <worldbody>
    <!-- At the flange the hand is turned -45 deg about its axis, as on the Panda. -->
    <body name="gripper_base" quat="0.9238795 0 0 -0.3826834" childclass="hand" gravcomp="1">
      <!-- Narrower (3 cm) than a cube across the jaws, so the palm clears a column standing
           next to the cube being placed. -->
      <geom name="gripper_palm" size="0.015 0.09 0.03" pos="0 0 0.03"/>
      <!-- Tool centre point: midway between the pads, z out of the gripper, y along the
           squeeze direction. It sits 0.135 below the flange (long 9 cm fingers) so that the
           flange clears a column three cubes high next to a cube being set on the table. -->
      <site name="tcp" pos="0 0 0.135" size="0.005" rgba="1 0 0 1" group="4"/>
      <body name="finger_left" pos="0 0 0.06" childclass="finger" gravcomp="1">
        <joint name="finger_left"/>
        <!-- At joint value q the pad's inner face is at y = q: the jaws open to 8 cm for a
             5 cm cube. -->
        <geom name="finger_left" size="0.01 0.006 0.045" pos="0 0.009 0.045"/>
        <geom name="finger_left_pad" class="pad" size="0.01 0.0015 0.014" pos="0 0.0015 0.075"/>
      </body>
      <body name="finger_right" pos="0 0 0.06" quat="0 0 0 1" childclass="finger" gravcomp="1">
        <joint name="finger_right"/>
        <geom name="finger_right" size="0.01 0.006 0.045" pos="0 0.009 0.045"/>
        <geom name="finger_right_pad" class="pad" size="0.01 0.0015 0.014" pos="0 0.0015 0.075"/>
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
    <!-- Commanding 0 on a 5 cm cube (contact at 0.025) squeezes with 400 * 0.025 = 10 N on the
         tendon, 5 N per pad: ten times the cube's weight with friction 1.2, well inside
         the force limit so the grip force stays proportional and smooth. -->
    <position name="gripper" tendon="gripper" kp="400" kv="10" ctrlrange="0 0.04"
              forcerange="-40 40"/>
  </actuator>

  <keyframe>
    <!-- Jaws open (sim/scene.py copies this into the composed scene's "home"). -->
    <key name="home" qpos="0.04 0.04" ctrl="0.04"/>
  </keyframe>
</mujoco>
