<mujoco model="ppbr_suction">
  <!--
    A vacuum cup on a stem: MuJoCo's adhesion actuator pulls the cup's geom onto whatever it
    touches, so the cup holds a cube by its top face through the actuator's force alone (no
    weld). Released (ctrl 0), the cube rests where physics leaves it.

    Attached at the arm's flange site by sim/scene.py (World.load(gripper="suction")); it
    also loads on its own, fixed to the world. Physics options are the scene's (scene.xml).
    Settings measured in tests/test_suction.py and `ppbr-sim place --gripper suction`.
  -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="suction">
      <geom contype="0" conaffinity="1" condim="3" density="1000" rgba="0.2 0.2 0.22 1"/>
      <!--
        The cup: a 30 mm square, 3 mm pad. Adhesion acts only through contacts, so the cup
        detects contacts 3 mm before it touches. In mujoco 4.0.1 that is `gap` alone (margin 0):
        geom_gap is "additional contact detection buffer" beyond the margin, and contacts in it
        are inactive (contact.exclude 1) yet carry the adhesion, so the cup pulls a cube it
        hovers over and holds it touching. (`margin` 3 mm with `gap` 3 mm, as NOTES.md has it,
        makes an active 3 mm layer instead: includemargin 3 mm, the cube hung 2.95 mm below
        the pad at the layer's edge, bounced out of it and was lost in the lift.)
        condim 4 with friction 1: the cube neither slides nor spins on the cup while the arm
        turns and carries it (the adhesion presses it on with the actuator's force).
        Measured with the planner (500 Hz servo targets, planner/motion.py, at the 2 ms step
        the scene had then): a 10 cm lift at 0.1 m/s left the cube within 0.12 mm of the cup; a
        0.36 m transport at 0.25 m/s slid it 2.4 mm (gain 20) and 3.2 mm (gain 10), which the
        pre-release correction removes.
        solimp 0.9 0.95 (softer than the pads' 0.95 0.99): at the scene's 3 ms step the stiffer
        cup let the cube go in transport in 5 of 5 `ppbr-sim place --gripper suction` trials;
        with 0.9 0.95 all 20 trials succeed, median / max error 0.15 / 0.88 mm, as at 2 ms with
        0.95 0.99 (0.15 / 0.87 mm).
      -->
      <default class="cup">
        <geom type="box" condim="4" friction="1 0.01 0.0001" margin="0" gap="0.003"
              solref="0.004 1" solimp="0.9 0.95 0.001" rgba="0.15 0.5 0.85 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Turned -45 deg about the flange like the jaws, so that both tools share one frame. -->
    <body name="gripper_base" quat="0.9238795 0 0 -0.3826834" childclass="suction" gravcomp="1">
      <!-- The stem: 24 mm across, narrower than a cube, so that it clears a column standing
           next to the cube being placed (as the jaws' palm does). -->
      <geom name="suction_stem" type="cylinder" size="0.012 0.05355" pos="0 0 0.05355"/>
      <!-- Tool centre point where a held cube's centre is, as for the jaws: 0.135 below the
           flange, z out of the tool; the cup's face is half a cube (24.9 mm, the cubes'
           boxes are 49.8 mm) above it. -->
      <site name="tcp" pos="0 0 0.135" size="0.005" rgba="1 0 0 1" group="4"/>
      <body name="suction_cup" pos="0 0 0.1086" gravcomp="1">
        <geom name="suction_cup" class="cup" size="0.015 0.015 0.0015"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- ctrl 1 pulls the cup onto the cube with `gain` newtons: 20 N, twenty times the cube's
         weight, so that friction on the cup (mu 1) carries the cube's inertia in transport
         (see the measurements above). -->
    <adhesion name="suction" body="suction_cup" ctrlrange="0 1" gain="20"/>
  </actuator>

  <keyframe>
    <!-- Suction off (sim/scene.py copies this into the composed scene's "home"). -->
    <key name="home" ctrl="0"/>
  </keyframe>
</mujoco>
