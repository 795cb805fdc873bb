<mujoco model="ppbr scene">
  <!--
    The block-building world: a table, twelve 5 cm cubes in two supply rows, the human's
    kinematic hand and the arm (arm.xml, to its flange). The arm's end effector (jaws.xml or
    suction.xml) is attached at the flange when the scene is loaded: sim/scene.py,
    World.load(gripper=...). Layout: docs/ARCHITECTURE.md, "Scene layout".

    Physics settings, measured on this scene with the human's hand building a six-block
    structure (six random anchors; tests/test_hand.py and tests/test_world.py check the errors
    and the real-time factor):
    - sleep enabled: resting cubes leave the pipeline. CPU real-time factor 32-42 with it,
      8 without (same placement errors, 0.13 mm median either way). Contacts and the hand's
      weld wake sleeping cubes (MuJoCo docs, "Sleeping islands").
    - timestep 3 ms. `ppbr-sim place --trials 20` (jaws, 54 robot placements): median / max
      error 0.22 / 0.66 mm at 2 ms, 0.17 / 0.66 mm at 3 ms, 0.19 / 0.87 mm at 4 ms; the vacuum
      cup (suction.xml) places as well at 3 ms as at 2 ms with its softer solimp. The
      corrigibility episode's physics took 0.36 s at 2 ms and 0.25 s at 3 ms (a third fewer
      steps). The hand alone would also place within 0.7 mm at 4-5 ms
      (neighbours move 0.05 mm). At 3 ms MuJoCo raises contact time constants below two
      timesteps (the pads' 4 ms, the cubes' 5 ms) to 6 ms
      (the cubes' stack below).
    - Newton solver: CG left stacked cubes 13-35 mm off and knocked one off the table.
      Newton needs few iterations here (5 gave identical results); 20 is a cap.
    - elliptic cones with impratio 10, as NOTES.md and arm.xml ask for friction grasps
      (pyramidal or impratio 1 place the hand's cubes equally well).
    - implicitfast integrator: damping of the arm's position servos is integrated implicitly.
    - noslip_iterations 3, for the jaws' friction grasp: without it the held cube slipped
      5.2 mm down the pads (and 3.6 mm across them) over a lift, a 0.5 m transport and three
      10 cm up-and-down moves; with it, 1.7 mm and 0.4 mm (the planner's pre-release
      correction removes the rest). With impratio 50 (and no noslip) the pads lost the cube
      in the first lift. The noslip pass cost a quarter of mj_step's time over the
      corrigibility episode (0.57 s of physics with it on throughout, 0.43 s off), so
      sim.world.World runs it only while the arm grips a cube (World.hold_by_friction); the
      episode's placement errors are the same to 1 um (0.110 / 0.155 mm). (All at the 2 ms
      step. At 3 ms, noslip off while gripping: `ppbr-sim place --trials 20` median / max
      0.40 / 3.46 mm with 6 outliers beyond 2 mm, against 0.17 / 0.66 mm with it.)
  -->
  <include file="arm.xml"/>

  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.003" integrator="implicitfast" solver="Newton" iterations="20"
          ls_iterations="20" cone="elliptic" impratio="10" noslip_iterations="3">
    <flag sleep="enable"/>
  </option>

  <size memory="20M"/>

  <statistic center="0.5 0 0.2" extent="0.9"/>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="150" elevation="-30"/>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.25 0.25 0.25" specular="0 0 0"/>
    <quality shadowsize="2048"/>
    <rgba haze="0.15 0.25 0.35 1"/>
  </visual>

  <asset>
    <!-- A plain floor, in the mean colour of the checker texture it had (the colour the
         recordings drew it in already). On Mesa's llvmpipe, the CPU renderer here, texturing
         the floor (half the video's picture) cost a third of each frame: 15.6 against 10.3 ms
         (medians of 6 alternations, rasterizing on the rendering thread, as `run`'s workers
         do); the corrigibility PPBR video episode took 16.9-21.1 s textured and 13.3-13.9 s
         plain that way, 13.2-13.8 s and 10.4-11.8 s with llvmpipe's own threads (3
         alternations each). A recording no longer sends its writer the 0.79 MB of texels. -->
    <material name="floor" rgba="0.154 0.253 0.353 1" reflectance="0.1"/>
    <material name="table" rgba="0.62 0.50 0.38 1"/>
    <material name="table_leg" rgba="0.35 0.28 0.22 1"/>
    <material name="human_cube" rgba="0.90 0.45 0.10 1"/>
    <material name="robot_cube" rgba="0.15 0.45 0.85 1"/>
    <material name="human_supply" rgba="0.90 0.45 0.10 0.25"/>
    <material name="robot_supply" rgba="0.15 0.45 0.85 0.25"/>
    <material name="hand" rgba="0.95 0.80 0.70 0.6"/>
  </asset>

  <default>
    <default class="scene">
      <!-- Static furniture: collides with everything that moves (contype/conaffinity 1). -->
      <geom contype="1" conaffinity="1" friction="1 0.005 0.0001"/>
      <default class="table_leg">
        <geom type="box" size="0.03 0.03 0.36" pos="0 0 -0.39" material="table_leg"
              contype="0" conaffinity="0"/>
      </default>
    </default>
    <default class="cube">
      <!--
        A 0.1 kg cube on the 5 cm lattice. Its box is 49.8 mm: with exactly 50 mm, a cube
        lowered into the cell beside another one touches it at zero distance and pushed it
        by 1.4-9.6 mm and up to 10 degrees (measured with the hand); with a 0.2 mm
        clearance neighbours move less than 0.05 mm. solref 0.005 stiffens the contact (MuJoCo
        makes it 6 ms at the 3 ms step): the top of a stack of three rests 0.63 mm below its
        lattice point (0.5 mm of it from the clearance; 0.62 mm at the 2 ms step) against
        1.03 mm with the default 0.02 (measured at 2 ms).
        condim 4 adds torsional friction, so that a cube resists spinning on another.
      -->
      <geom type="box" size="0.0249 0.0249 0.0249" mass="0.1" condim="4"
            friction="1 0.005 0.0001" solref="0.005 1" solimp="0.95 0.99 0.001"
            contype="1" conaffinity="1"/>
      <joint type="free" damping="0.0005"/>
    </default>
    <default class="supply">
      <site type="box" size="0.24 0.045 0.0005" group="2"/>
    </default>
    <default class="human_hand">
      <!-- The human's hand is kinematic and never touches anything: visual only. -->
      <geom type="ellipsoid" size="0.045 0.035 0.02" pos="0 0 0.045" material="hand"
            contype="0" conaffinity="0" mass="0" group="1"/>
    </default>
    <default class="human_grip">
      <!-- Weld set from the cube's pose at grasp time (sim/hand.py writes relpose). -->
      <equality solref="0.01 1" solimp="0.95 0.99 0.001" active="false"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0.4 -0.6 1.6" dir="0 0.4 -1" directional="true" castshadow="true"
           diffuse="0.7 0.7 0.7"/>
    <light name="fill" pos="1.4 0.8 1.2" dir="-0.7 -0.4 -0.6" directional="true"
           castshadow="false" diffuse="0.3 0.3 0.3"/>

    <geom name="floor" class="scene" type="plane" size="0 0 0.05" pos="0 0 -0.75"
          material="floor"/>

    <!-- Table: top surface at z = 0 (sim.world.TABLE_Z), x in [-0.3, 1.1], y in [-0.6, 0.6]. -->
    <body name="table" pos="0.4 0 0" childclass="scene">
      <geom name="table" type="box" size="0.7 0.6 0.02" pos="0 0 -0.02" material="table"/>
      <geom name="table_leg0" class="table_leg" pos="0.63 0.53 -0.39"/>
      <geom name="table_leg1" class="table_leg" pos="0.63 -0.53 -0.39"/>
      <geom name="table_leg2" class="table_leg" pos="-0.63 0.53 -0.39"/>
      <geom name="table_leg3" class="table_leg" pos="-0.63 -0.53 -0.39"/>
    </body>

    <!-- Supply areas: the rows of home poses, x from 0.30 with spacing 0.08. -->
    <site name="supply_human" class="supply" pos="0.5 0.35 0.0005" material="human_supply"/>
    <site name="supply_robot" class="supply" pos="0.5 -0.35 0.0005" material="robot_supply"/>

    <!-- Cubes at their home poses (sim.world.World.reset puts them back there). -->
    <body name="cube_h0" pos="0.30 0.35 0.025" childclass="cube">
      <freejoint name="cube_h0"/><geom name="cube_h0" material="human_cube"/>
    </body>
    <body name="cube_h1" pos="0.38 0.35 0.025" childclass="cube">
      <freejoint name="cube_h1"/><geom name="cube_h1" material="human_cube"/>
    </body>
    <body name="cube_h2" pos="0.46 0.35 0.025" childclass="cube">
      <freejoint name="cube_h2"/><geom name="cube_h2" material="human_cube"/>
    </body>
    <body name="cube_h3" pos="0.54 0.35 0.025" childclass="cube">
      <freejoint name="cube_h3"/><geom name="cube_h3" material="human_cube"/>
    </body>
    <body name="cube_h4" pos="0.62 0.35 0.025" childclass="cube">
      <freejoint name="cube_h4"/><geom name="cube_h4" material="human_cube"/>
    </body>
    <body name="cube_h5" pos="0.70 0.35 0.025" childclass="cube">
      <freejoint name="cube_h5"/><geom name="cube_h5" material="human_cube"/>
    </body>
    <body name="cube_r0" pos="0.30 -0.35 0.025" childclass="cube">
      <freejoint name="cube_r0"/><geom name="cube_r0" material="robot_cube"/>
    </body>
    <body name="cube_r1" pos="0.38 -0.35 0.025" childclass="cube">
      <freejoint name="cube_r1"/><geom name="cube_r1" material="robot_cube"/>
    </body>
    <body name="cube_r2" pos="0.46 -0.35 0.025" childclass="cube">
      <freejoint name="cube_r2"/><geom name="cube_r2" material="robot_cube"/>
    </body>
    <body name="cube_r3" pos="0.54 -0.35 0.025" childclass="cube">
      <freejoint name="cube_r3"/><geom name="cube_r3" material="robot_cube"/>
    </body>
    <body name="cube_r4" pos="0.62 -0.35 0.025" childclass="cube">
      <freejoint name="cube_r4"/><geom name="cube_r4" material="robot_cube"/>
    </body>
    <body name="cube_r5" pos="0.70 -0.35 0.025" childclass="cube">
      <freejoint name="cube_r5"/><geom name="cube_r5" material="robot_cube"/>
    </body>

    <!-- The human's hand, parked above its supply row. -->
    <body name="hand" mocap="true" pos="0.5 0.45 0.25" childclass="human_hand">
      <geom name="hand"/>
      <site name="hand" size="0.004" rgba="1 0.8 0.7 1" group="3"/>
    </body>

    <!-- Cameras for the demo video. -->
    <!-- front34: from the front right of the arm, aimed at (0.4, 0, 0.2); top: x up. -->
    <camera name="front34" pos="1.75 -1.1 1.15" xyaxes="0.632 0.775 0 -0.371 0.303 0.878"
            fovy="40"/>
    <camera name="top" pos="0.45 0 1.6" xyaxes="0 -1 0 1 0 0" fovy="40"/>
  </worldbody>

  <equality>
    <weld name="hand_grip_h0" class="human_grip" body1="hand" body2="cube_h0"/>
    <weld name="hand_grip_h1" class="human_grip" body1="hand" body2="cube_h1"/>
    <weld name="hand_grip_h2" class="human_grip" body1="hand" body2="cube_h2"/>
    <weld name="hand_grip_h3" class="human_grip" body1="hand" body2="cube_h3"/>
    <weld name="hand_grip_h4" class="human_grip" body1="hand" body2="cube_h4"/>
    <weld name="hand_grip_h5" class="human_grip" body1="hand" body2="cube_h5"/>
  </equality>
</mujoco>
