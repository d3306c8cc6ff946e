<!--
  Franka Emika Panda (7 DOF, no hand) for avsc: primitive geometry only.

  Kinematic and inertial parameters (link frames, masses, centres of mass,
  inertia tensors, joint limits, torque limits, armature 0.1 kg m^2 and
  damping 1 N m s/rad per joint) are taken from the MuJoCo Menagerie model
  franka_emika_panda/panda_nohand.xml, released under the Apache License 2.0
  (franka_emika_panda/LICENSE in the Menagerie names its copyright holders):

    Licensed under the Apache License, Version 2.0 (the "License");
    you may not use this file except in compliance with the License.
    You may obtain a copy of the License at
        http://www.apache.org/licenses/LICENSE-2.0
    Unless required by applicable law or agreed to in writing, software
    distributed under the License is distributed on an "AS IS" BASIS,
    WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
    See the License for the specific language governing permissions and
    limitations under the License.

  The same inertial values appear in example-robot-data's panda.urdf
  (BSD-3-Clause). This file was written for avsc: the geometry is a set of
  capsules that stand for the links (approximate, for clearance and
  rendering, not the Franka meshes), the actuators are torque motors with the
  published torque limits, and the site "flange" is the flange frame
  (URDF panda_link8, 0.107 m along the axis of joint 7).
  Changes from the source: meshes removed, capsules added, position servos
  replaced by motors, site renamed and without the hand's 45 deg rotation.
-->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001"/>

  <default>
    <default class="panda">
      <joint armature="0.1" damping="1" axis="0 0 1" range="-2.8973 2.8973"/>
      <motor ctrlrange="-87 87" forcerange="-87 87"/>
      <geom type="capsule" contype="1" conaffinity="0" group="1" rgba="0.92 0.93 0.93 1"/>
      <default class="wrist">
        <motor ctrlrange="-12 12" forcerange="-12 12"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="panda">
      <inertial mass="0.629769" pos="-0.041018 -0.00014 0.049974"
          fullinertia="0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6"/>
      <geom name="link0_capsule" fromto="0 0 0.05 0 0 0.2" size="0.07"/>
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762"
            fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1"/>
        <geom name="link1_capsule" fromto="0 0 -0.13 0 0 0" size="0.06"/>
        <body name="link2" quat="1 -1 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
              fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom name="link2_capsule" fromto="0 0 0 0 -0.316 0" size="0.06"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502"
                fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3"/>
            <geom name="link3_capsule" fromto="0 0 0 0.0825 0 0" size="0.06"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454"
                  fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom name="link4_capsule" fromto="0 0 0 -0.0825 0.1 0" size="0.06"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437"
                    fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5"/>
                <geom name="link5_capsule" fromto="0 0 -0.284 0 0 0" size="0.055"/>
                <body name="link6" quat="1 1 0 0">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517"
                      fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom name="link6_capsule" fromto="0 0 0 0.088 0 0" size="0.05"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597"
                        fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7"/>
                    <geom name="link7_capsule" fromto="0 0 0 0 0 0.107" size="0.05"/>
                    <site name="flange" pos="0 0 0.107" size="0.01"/>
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
    <motor class="panda" name="motor1" joint="joint1"/>
    <motor class="panda" name="motor2" joint="joint2"/>
    <motor class="panda" name="motor3" joint="joint3"/>
    <motor class="panda" name="motor4" joint="joint4"/>
    <motor class="wrist" name="motor5" joint="joint5"/>
    <motor class="wrist" name="motor6" joint="joint6"/>
    <motor class="wrist" name="motor7" joint="joint7"/>
  </actuator>

  <keyframe>
    <!-- Franka's "ready" pose: away from the q2 = 0 alignment of the axes of joints 1 and 3,
         where the self-motion is a pure internal rotation that moves no link -->
    <key name="home" qpos="0 -0.785398 0 -2.356194 0 1.570796 0.785398"/>
  </keyframe>
</mujoco>
