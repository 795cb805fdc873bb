<mujoco model="ppbr_arm">
  <!--
    A 7-DoF arm with the Franka Emika Panda's published kinematics (modified DH:
    d1 = 0.333, d3 = 0.316, a4 = 0.0825, a5 = -0.0825, d5 = 0.384, a7 = 0.088, flange 0.107)
    and joint ranges, built from primitive geoms, up to the flange (site "flange").

    The end effector is a file of its own, attached at the flange by sim/scene.py
    (jaws.xml: the parallel jaws; suction.xml: a vacuum cup), so that both share this arm.
    Included by scene.xml with <include file="arm.xml"/>, before any other joint or actuator,
    so that the keyframe "home" (arm first in qpos and ctrl) lines up with the full scene; it
    also loads on its own. Physics options live in the scene only (scene.xml); the arm asks
    for none of its own.
  -->
  <compiler angle="radian" autolimits="true"/>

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
                    <!-- The flange, 0.107 along link7's z: where an end effector (jaws.xml,
                         suction.xml) is attached (sim/scene.py). -->
                    <site name="flange" pos="0 0 0.107" size="0.005" group="4"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="actuator1" joint="joint1" class="arm" ctrlrange="-2.8973 2.8973"/>
    <position name="actuator2" joint="joint2" class="arm" ctrlrange="-1.7628 1.7628"/>
    <position name="actuator3" joint="joint3" class="arm" ctrlrange="-2.8973 2.8973"/>
    <position name="actuator4" joint="joint4" class="arm" ctrlrange="-3.0718 -0.0698"/>
    <position name="actuator5" joint="joint5" class="wrist" ctrlrange="-2.8973 2.8973"/>
    <position name="actuator6" joint="joint6" class="wrist" ctrlrange="-0.0175 3.7525"/>
    <position name="actuator7" joint="joint7" class="wrist" ctrlrange="-2.8973 2.8973"/>
  </actuator>

  <keyframe>
    <!-- Arm over the workspace, tool pointing down (the end effector's own keyframe "home"
         sets its joints and actuator: sim/scene.py). -->
    <key name="home" qpos="0 -0.7854 0 -2.3562 0 1.5708 0.7854"
         ctrl="0 -0.7854 0 -2.3562 0 1.5708 0.7854"/>
  </keyframe>
</mujoco>
