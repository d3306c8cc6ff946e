<!--
  KUKA LBR iiwa 14 R820 (7 DOF) for avsc: primitive geometry only.

  Kinematic and inertial parameters (link frames, masses, centres of mass,
  principal inertias, joint limits) are taken from the MuJoCo Menagerie model
  kuka_iiwa_14/iiwa14.xml, itself derived from the iiwa 14 URDF of the Drake
  project (manipulation/models/iiwa_description).  That model is released
  under the BSD-3-Clause License (kuka_iiwa_14/LICENSE in the Menagerie), whose
  terms, for its copyright holders named in that LICENSE file, are:

    Redistribution and use in source and binary forms, with or without
    modification, are permitted provided that the following conditions are
    met: (1) Redistributions of source code must retain the above copyright
    notice, this list of conditions and the following disclaimer.
    (2) Redistributions in binary form must reproduce the above copyright
    notice, this list of conditions and the following disclaimer in the
    documentation and/or other materials provided with the distribution.
    (3) Neither the name of the copyright holder nor the names of its
    contributors may be used to endorse or promote products derived from this
    software without specific prior written permission.
    THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS
    IS" AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO,
    THE IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR
    PURPOSE ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR
    CONTRIBUTORS BE LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL,
    EXEMPLARY, OR CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO,
    PROCUREMENT OF SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR
    PROFITS; OR BUSINESS INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF
    LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING
    NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE OF THIS
    SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.

  This file was written for avsc.  Changes from the source: meshes and the
  collision spheres removed, one capsule per link added (approximate, for
  clearance and rendering), position servos replaced by torque motors with
  the maximum joint torques of KUKA's data sheet for the LBR iiwa 14 R820
  (320, 320, 176, 176, 110, 40, 40 N m), and an armature of 0.1 kg m^2 with
  damping 1 N m s/rad on every joint.  The source model has no armature; the
  iiwa's light wrist then makes any 1 kHz task-space law unstable, whereas
  real geared joints carry the reflected inertia of their rotors.  0.1 is the
  value of the Panda model, not an identified iiwa figure.  The site
  "flange" is the media flange, 0.045 m along the axis of joint 7.
-->
<mujoco model="iiwa14">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001"/>

  <default>
    <default class="iiwa">
      <joint armature="0.1" damping="1" axis="0 0 1"/>
      <geom type="capsule" contype="1" conaffinity="0" group="1" rgba="0.6 0.6 0.6 1"/>
      <default class="a1">
        <joint range="-2.96706 2.96706"/>
        <motor ctrlrange="-320 320" forcerange="-320 320"/>
      </default>
      <default class="a2">
        <joint range="-2.0944 2.0944"/>
        <motor ctrlrange="-320 320" forcerange="-320 320"/>
      </default>
      <default class="a3">
        <joint range="-2.96706 2.96706"/>
        <motor ctrlrange="-176 176" forcerange="-176 176"/>
      </default>
      <default class="a4">
        <joint range="-2.0944 2.0944"/>
        <motor ctrlrange="-176 176" forcerange="-176 176"/>
      </default>
      <default class="a5">
        <joint range="-2.96706 2.96706"/>
        <motor ctrlrange="-110 110" forcerange="-110 110"/>
      </default>
      <default class="a6">
        <joint range="-2.0944 2.0944"/>
        <motor ctrlrange="-40 40" forcerange="-40 40"/>
      </default>
      <default class="a7">
        <joint range="-3.05433 3.05433"/>
        <motor ctrlrange="-40 40" forcerange="-40 40"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="iiwa">
      <inertial mass="5" pos="-0.1 0 0.07" diaginertia="0.05 0.06 0.03"/>
      <geom name="base_capsule" fromto="0 0 0.03 0 0 0.12" size="0.1"/>
      <body name="link1" pos="0 0 0.1575">
        <inertial mass="5.76" pos="0 -0.03 0.12" diaginertia="0.0333 0.033 0.0123"/>
        <joint name="joint1" class="a1"/>
        <geom name="link1_capsule" fromto="0 0 0 0 0 0.2025" size="0.08"/>
        <body name="link2" pos="0 0 0.2025" quat="0 0 1 1">
          <inertial mass="6.35" pos="0.0003 0.059 0.042" diaginertia="0.0305 0.0304 0.011"/>
          <joint name="joint2" class="a2"/>
          <geom name="link2_capsule" fromto="0 0 0 0 0.2045 0" size="0.08"/>
          <body name="link3" pos="0 0.2045 0" quat="0 0 1 1">
            <inertial mass="3.5" pos="0 0.03 0.13" diaginertia="0.025 0.0238 0.0076"/>
            <joint name="joint3" class="a3"/>
            <geom name="link3_capsule" fromto="0 0 0 0 0 0.2155" size="0.075"/>
            <body name="link4" pos="0 0 0.2155" quat="1 1 0 0">
              <inertial mass="3.5" pos="0 0.067 0.034" diaginertia="0.017 0.0164 0.006"/>
              <joint name="joint4" class="a4"/>
              <geom name="link4_capsule" fromto="0 0 0 0 0.1845 0" size="0.075"/>
              <body name="link5" pos="0 0.1845 0" quat="0 0 1 1">
                <inertial mass="3.5" pos="0.0001 0.021 0.076" diaginertia="0.01 0.0087 0.00449"/>
                <joint name="joint5" class="a5"/>
                <geom name="link5_capsule" fromto="0 0 0 0 0 0.2155" size="0.065"/>
                <body name="link6" pos="0 0 0.2155" quat="1 1 0 0">
                  <inertial mass="1.8" pos="0 0.0006 0.0004" diaginertia="0.0049 0.0047 0.0036"/>
                  <joint name="joint6" class="a6"/>
                  <geom name="link6_capsule" fromto="0 0 0 0 0.081 0" size="0.06"/>
                  <body name="link7" pos="0 0.081 0" quat="0 0 1 1">
                    <inertial mass="1.2" pos="0 0 0.02" diaginertia="0.001 0.001 0.001"/>
                    <joint name="joint7" class="a7"/>
                    <geom name="link7_capsule" fromto="0 0 0 0 0 0.045" size="0.05"/>
                    <site name="flange" pos="0 0 0.045" size="0.01"/>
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
    <motor class="a1" name="motor1" joint="joint1"/>
    <motor class="a2" name="motor2" joint="joint2"/>
    <motor class="a3" name="motor3" joint="joint3"/>
    <motor class="a4" name="motor4" joint="joint4"/>
    <motor class="a5" name="motor5" joint="joint5"/>
    <motor class="a6" name="motor6" joint="joint6"/>
    <motor class="a7" name="motor7" joint="joint7"/>
  </actuator>

  <keyframe>
    <!-- q6 != 0: away from the alignment of the axes of joints 5 and 7 (and q2 != 0: 1 and 3),
         where the self-motion is a pure internal rotation that moves no link -->
    <key name="home" qpos="0 0.785398 0 -1.5708 0 0.785398 0"/>
  </keyframe>
</mujoco>
