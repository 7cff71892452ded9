<!-- Derived by ablate's scripts/derive_g1.py from Unitree's g1_23dof.xml
     (sha256 aaca282f79cc4cdd20fafa27656e766e35eb1455edb6f341165e27b137a036b6; BSD 3-Clause, see LICENSE beside this file).
     Same bodies, joints, inertials, actuators, sensors and sites; every mesh geom is
     a fitted box or capsule (same contype/conaffinity/group). Body pairs whose fitted
     collision geoms overlap at the task's nominal pose, excluded from self-collision:
       none
     MuJoCo 4.0.1. -->
<mujoco model="g1_23dof">
  <compiler angle="radian"/>

  <statistic extent="0.8" center="1 0.7 1"/>

  <visual>
    <global azimuth="-140" elevation="-20"/>
    <headlight diffuse="0.6 0.6 0.6" specular="0.9 0.9 0.9"/>
    <rgba haze="0.15 0.25 0.35 1"/>
  </visual>

  <asset>
    <texture type="skybox" colorspace="auto" builtin="flat" rgb1="0 0 0" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" colorspace="auto" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texrepeat="5 5" texuniform="true" reflectance="0.2"/>
  </asset>

  <worldbody>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane"/>
    <light pos="1 0 3.5" type="directional"/>
    <body name="pelvis" pos="0 0 0.793">
      <inertial pos="0 0 -0.07605" quat="1 0 -0.000399148 0" mass="3.813" diaginertia="0.010549 0.0093089 0.0079184"/>
      <joint name="floating_base_joint" type="free"/>
      <geom size="0.0486394 0.0641328 0.072962" pos="-0.000561299 -0.000399212 -0.0729128" quat="-0.00734603 0.999769 -0.000199972 -0.0202184" type="box" contype="0" conaffinity="0" group="1" rgba="0.2 0.2 0.2 1" density="0"/>
      <geom size="0.0616479 0.0653078 0.0654307" pos="-0.00121612 -0.000686029 -0.0821447" quat="0.134179 0.128943 -0.686001 0.703401" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
      <geom size="0.0616479 0.0653078 0.0654307" pos="-0.00121612 -0.000686029 -0.0821447" quat="0.134179 0.128943 -0.686001 0.703401" type="box" rgba="0.7 0.7 0.7 1"/>
      <site name="imu_in_pelvis" size="0.01" pos="0.04525 0 -0.08339"/>
      <body name="left_hip_pitch_link" pos="0 0.064452 -0.1027">
        <inertial pos="0.002741 0.047791 -0.02606" quat="0.954862 0.293964 0.0302556 0.030122" mass="1.35" diaginertia="0.00181517 0.00153422 0.00116212"/>
        <joint name="left_hip_pitch_joint" range="-2.5307 2.8798" actuatorfrcrange="-88 88" axis="0 1 0"/>
        <geom size="0.0400009 0.0478891 0.0589908" pos="-0.00348227 0.0456156 -0.028194" quat="0.171755 -0.00704215 0.882167 0.438443" type="box" contype="0" conaffinity="0" group="1" rgba="0.2 0.2 0.2 1" density="0"/>
        <geom size="0.0400009 0.0478891 0.0589908" pos="-0.00348227 0.0456156 -0.028194" quat="0.171755 -0.00704215 0.882167 0.438443" type="box" rgba="0.2 0.2 0.2 1"/>
        <body name="left_hip_roll_link" pos="0 0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 -0.001045 -0.087934" quat="0.977808 -1.97119e-05 0.205576 -0.0403793" mass="1.52" diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="left_hip_roll_joint" range="-0.5236 2.9671" actuatorfrcrange="-88 88" axis="1 0 0"/>
          <geom size="0.0485809 0.0394508" pos="0.0458134 4.22285e-05 -0.0542242" quat="0.698507 0.119914 0.104326 0.697728" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
          <geom size="0.0485809 0.0394508" pos="0.0458134 4.22285e-05 -0.0542242" quat="0.698507 0.119914 0.104326 0.697728" type="capsule" rgba="0.7 0.7 0.7 1"/>
          <body name="left_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 -0.010981 -0.15078" quat="0.600598 0.15832 0.223482 0.751181" mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="left_hip_yaw_joint" range="-2.7576 2.7576" actuatorfrcrange="-88 88"/>
            <geom size="0.0485451 0.0734669" pos="-0.0391658 -0.0026793 -0.107085" quat="-0.152762 0.58694 0.785331 -0.124182" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
            <geom size="0.0485451 0.0734669" pos="-0.0391658 -0.0026793 -0.107085" quat="-0.152762 0.58694 0.785331 -0.124182" type="capsule" rgba="0.7 0.7 0.7 1"/>
            <body name="left_knee_link" pos="-0.078273 0.0021489 -0.17734" quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 0.003964 -0.12074" quat="0.923418 -0.0327699 0.0158246 0.382067" mass="1.932" diaginertia="0.0113804 0.0112778 0.00146458"/>
              <joint name="left_knee_joint" range="-0.087267 2.8798" actuatorfrcrange="-139 139" axis="0 1 0"/>
              <geom size="0.0408814 0.125531" pos="0.00959052 -0.00272935 -0.141608" quat="-0.0213721 -0.686483 0.726647 -0.0163977" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
              <geom size="0.0408814 0.125531" pos="0.00959052 -0.00272935 -0.141608" quat="-0.0213721 -0.686483 0.726647 -0.0163977" type="capsule" rgba="0.7 0.7 0.7 1"/>
              <body name="left_ankle_pitch_link" pos="0 -9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053" mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="left_ankle_pitch_joint" range="-0.87267 0.5236" actuatorfrcrange="-50 50" axis="0 1 0"/>
                <geom size="0.00658714 0.0151139 0.0201369" pos="-0.00393528 5.77178e-05 -0.0102385" quat="0.659434 -0.273798 0.26725 -0.647116" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
                <geom size="0.00658714 0.0151139 0.0201369" pos="-0.00393528 5.77178e-05 -0.0102385" quat="0.659434 -0.273798 0.26725 -0.647116" type="box" rgba="0.7 0.7 0.7 1"/>
                <body name="left_ankle_roll_link" pos="0 0 -0.017558">
                  <inertial pos="0.026505 0 -0.016425" quat="-0.000481092 0.728482 -0.000618967 0.685065" mass="0.608" diaginertia="0.00167218 0.0016161 0.000217621"/>
                  <joint name="left_ankle_roll_joint" range="-0.2618 0.2618" actuatorfrcrange="-50 50" axis="1 0 0"/>
                  <geom size="0.0312527 0.0697006" pos="0.0408182 0.000268878 -0.0100704" quat="0.737473 -0.00478553 -0.675332 0.00610782" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.2 0.2 0.2 1" density="0"/>
                  <geom size="0.005" pos="-0.05 0.025 -0.03" rgba="0.2 0.2 0.2 1"/>
                  <geom size="0.005" pos="-0.05 -0.025 -0.03" rgba="0.2 0.2 0.2 1"/>
                  <geom size="0.005" pos="0.12 0.03 -0.03" rgba="0.2 0.2 0.2 1"/>
                  <geom size="0.005" pos="0.12 -0.03 -0.03" rgba="0.2 0.2 0.2 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip_pitch_link" pos="0 -0.064452 -0.1027">
        <inertial pos="0.002741 -0.047791 -0.02606" quat="0.954862 -0.293964 0.0302556 -0.030122" mass="1.35" diaginertia="0.00181517 0.00153422 0.00116212"/>
        <joint name="right_hip_pitch_joint" range="-2.5307 2.8798" actuatorfrcrange="-88 88" axis="0 1 0"/>
        <geom size="0.0399935 0.0477759 0.0589736" pos="-0.00346698 -0.0455594 -0.028303" quat="0.00834666 -0.172516 0.440115 0.881174" type="box" contype="0" conaffinity="0" group="1" rgba="0.2 0.2 0.2 1" density="0"/>
        <geom size="0.0399935 0.0477759 0.0589736" pos="-0.00346698 -0.0455594 -0.028303" quat="0.00834666 -0.172516 0.440115 0.881174" type="box" rgba="0.2 0.2 0.2 1"/>
        <body name="right_hip_roll_link" pos="0 -0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 0.001045 -0.087934" quat="0.977808 1.97119e-05 0.205576 0.0403793" mass="1.52" diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="right_hip_roll_joint" range="-2.9671 0.5236" actuatorfrcrange="-88 88" axis="1 0 0"/>
          <geom size="0.048553 0.0394639" pos="0.0458888 -1.02301e-06 -0.0542684" quat="0.696286 0.106589 0.11851 0.699843" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
          <geom size="0.048553 0.0394639" pos="0.0458888 -1.02301e-06 -0.0542684" quat="0.696286 0.106589 0.11851 0.699843" type="capsule" rgba="0.7 0.7 0.7 1"/>
          <body name="right_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 0.010981 -0.15078" quat="0.751181 0.223482 0.15832 0.600598" mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="right_hip_yaw_joint" range="-2.7576 2.7576" actuatorfrcrange="-88 88"/>
            <geom size="0.048428 0.0735191" pos="-0.0392511 0.00259533 -0.107041" quat="-0.12415 0.783116 0.589997 -0.15238" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
            <geom size="0.048428 0.0735191" pos="-0.0392511 0.00259533 -0.107041" quat="-0.12415 0.783116 0.589997 -0.15238" type="capsule" rgba="0.7 0.7 0.7 1"/>
            <body name="right_knee_link" pos="-0.078273 -0.0021489 -0.17734" quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 -0.003964 -0.12074" quat="0.923439 0.0345276 0.0116333 -0.382012" mass="1.932" diaginertia="0.011374 0.0112843 0.00146452"/>
              <joint name="right_knee_joint" range="-0.087267 2.8798" actuatorfrcrange="-139 139" axis="0 1 0"/>
              <geom size="0.0409886 0.12544" pos="0.00947053 0.00285896 -0.141553" quat="-0.0215403 0.684708 0.728324 0.0159814" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
              <geom size="0.0409886 0.12544" pos="0.00947053 0.00285896 -0.141553" quat="-0.0215403 0.684708 0.728324 0.0159814" type="capsule" rgba="0.7 0.7 0.7 1"/>
              <body name="right_ankle_pitch_link" pos="0 9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053" mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="right_ankle_pitch_joint" range="-0.87267 0.5236" actuatorfrcrange="-50 50" axis="0 1 0"/>
                <geom size="0.00658715 0.0151139 0.0201369" pos="-0.00393529 -5.77033e-05 -0.0102385" quat="0.647115 -0.267251 0.273798 -0.659434" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
                <geom size="0.00658715 0.0151139 0.0201369" pos="-0.00393529 -5.77033e-05 -0.0102385" quat="0.647115 -0.267251 0.273798 -0.659434" type="box" rgba="0.7 0.7 0.7 1"/>
                <body name="right_ankle_roll_link" pos="0 0 -0.017558">
                  <inertial pos="0.026505 0 -0.016425" quat="0.000481092 0.728482 0.000618967 0.685065" mass="0.608" diaginertia="0.00167218 0.0016161 0.000217621"/>
                  <joint name="right_ankle_roll_joint" range="-0.2618 0.2618" actuatorfrcrange="-50 50" axis="1 0 0"/>
                  <geom size="0.0312753 0.0696808" pos="0.0408208 -0.000404439 -0.010114" quat="0.00775849 -0.675303 -0.00741878 0.737463" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.2 0.2 0.2 1" density="0"/>
                  <geom size="0.005" pos="-0.05 0.025 -0.03" rgba="0.2 0.2 0.2 1"/>
                  <geom size="0.005" pos="-0.05 -0.025 -0.03" rgba="0.2 0.2 0.2 1"/>
                  <geom size="0.005" pos="0.12 0.03 -0.03" rgba="0.2 0.2 0.2 1"/>
                  <geom size="0.005" pos="0.12 -0.03 -0.03" rgba="0.2 0.2 0.2 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="torso_link" pos="-0.0039635 0 0.054">
        <inertial pos="0.0034309 0.00025505 0.174524" quat="0.99988 0.000261157 0.0149809 -0.0038211" mass="9.842" diaginertia="0.135151 0.123088 0.0327256"/>
        <joint name="waist_yaw_joint" range="-2.618 2.618" actuatorfrcrange="-88 88"/>
        <geom size="0.0619938 0.104883 0.145674" pos="0.00683269 -0.00339159 0.141332" quat="0.0745639 0.997168 0.00972593 -0.000882564" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
        <geom size="0.0619938 0.104883 0.145674" pos="0.00683269 -0.00339159 0.141332" quat="0.0745639 0.997168 0.00972593 -0.000882564" type="box" rgba="0.7 0.7 0.7 1"/>
        <geom size="0.0171972 0.0273054 0.0331063" pos="0.00945251 0.000312152 -0.0301911" quat="-0.00570508 0.829234 -0.00249588 -0.558866" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
        <geom size="0.00858018 0.0762233 0.0768165" pos="0.0040606 0.00266993 0.21725" quat="-0.0378234 -0.704777 -0.0393577 0.707326" type="box" contype="0" conaffinity="0" group="1" rgba="0.2 0.2 0.2 1" density="0"/>
        <geom size="0.00858018 0.0762233 0.0768165" pos="0.0040606 0.00266993 0.21725" quat="-0.0378234 -0.704777 -0.0393577 0.707326" type="box" rgba="0.2 0.2 0.2 1"/>
        <geom size="0.0638085 0.0658902 0.100044" pos="-0.00140865 -5.58898e-05 0.369726" quat="-0.0011204 0.994778 0.00316186 -0.102009" type="box" contype="0" conaffinity="0" group="1" rgba="0.2 0.2 0.2 1" density="0"/>
        <geom size="0.0638085 0.0658902 0.100044" pos="-0.00140865 -5.58898e-05 0.369726" quat="-0.0011204 0.994778 0.00316186 -0.102009" type="box" rgba="0.2 0.2 0.2 1"/>
        <geom size="0.0203539 0.0589565 0.0665306" pos="0.00283192 -4.18272e-05 -0.0225274" quat="-0.470426 -0.523686 -0.474506 0.528485" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
        <geom size="0.0203539 0.0589565 0.0665306" pos="0.00283192 -4.18272e-05 -0.0225274" quat="-0.470426 -0.523686 -0.474506 0.528485" type="box" rgba="0.7 0.7 0.7 1"/>
        <site name="imu_in_torso" size="0.01" pos="-0.03959 -0.00224 0.13792"/>
        <body name="left_shoulder_pitch_link" pos="0.0039563 0.10022 0.23778" quat="0.990264 0.139201 1.38722e-05 -9.86868e-05">
          <inertial pos="0 0.035892 -0.011628" quat="0.654152 0.0130458 -0.326267 0.68225" mass="0.718" diaginertia="0.000465864 0.000432842 0.000406394"/>
          <joint name="left_shoulder_pitch_joint" range="-3.0892 2.6704" actuatorfrcrange="-25 25" axis="0 1 0"/>
          <geom size="0.0321854 0.0358667 0.0482707" pos="0.000278615 0.0294806 -0.00346782" quat="0.944811 0.326165 0.0170292 -0.025664" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
          <geom size="0.03 0.025" pos="0 0.04 -0.01" quat="0.707107 0 0.707107 0" type="cylinder" rgba="0.7 0.7 0.7 1"/>
          <body name="left_shoulder_roll_link" pos="0 0.038 -0.013831" quat="0.990268 -0.139172 0 0">
            <inertial pos="-0.000227 0.00727 -0.063243" quat="0.701256 -0.0196223 -0.00710317 0.712604" mass="0.643" diaginertia="0.000691311 0.000618011 0.000388977"/>
            <joint name="left_shoulder_roll_joint" range="-1.5882 2.2515" actuatorfrcrange="-25 25" axis="1 0 0"/>
            <geom size="0.0344101 0.0474986 0.0576324" pos="-0.00170837 0.00381535 -0.0182338" quat="0.694888 -0.0842244 0.179398 -0.69127" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
            <geom size="0.03 0.015" pos="-0.004 0.006 -0.053" type="cylinder" rgba="0.7 0.7 0.7 1"/>
            <body name="left_shoulder_yaw_link" pos="0 0.00624 -0.1032">
              <inertial pos="0.010773 -0.002949 -0.072009" quat="0.716879 -0.0964829 -0.0679942 0.687134" mass="0.734" diaginertia="0.00106187 0.00103217 0.000400661"/>
              <joint name="left_shoulder_yaw_joint" range="-2.618 2.618" actuatorfrcrange="-25 25"/>
              <geom size="0.0397908 0.0345319" pos="0.00638719 -0.000765508 -0.0410007" quat="-0.228739 -0.0222403 0.161076 0.959812" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
              <geom size="0.0397908 0.0345319" pos="0.00638719 -0.000765508 -0.0410007" quat="-0.228739 -0.0222403 0.161076 0.959812" type="capsule" rgba="0.7 0.7 0.7 1"/>
              <body name="left_elbow_link" pos="0.015783 0 -0.080518">
                <inertial pos="0.064956 0.004454 -0.010062" quat="0.541765 0.636132 0.388821 0.388129" mass="0.6" diaginertia="0.000443035 0.000421612 0.000259353"/>
                <joint name="left_elbow_joint" range="-1.0472 2.0944" actuatorfrcrange="-25 25" axis="0 1 0"/>
                <geom size="0.0330167 0.0336109" pos="0.0394988 0.0110144 -0.00688127" quat="0.519807 0.627312 0.430703 0.388298" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
                <geom size="0.0330167 0.0336109" pos="0.0394988 0.0110144 -0.00688127" quat="0.519807 0.627312 0.430703 0.388298" type="capsule" rgba="0.7 0.7 0.7 1"/>
                <body name="left_wrist_roll_rubber_hand" pos="0.1 0.00188791 -0.01">
                  <inertial pos="0.107947 0.00163512 0.00202245" quat="0.494051 0.504265 0.48416 0.516933" mass="0.356929" diaginertia="0.00200292 0.0019426 0.000195232"/>
                  <joint name="left_wrist_roll_joint" range="-1.97222 1.97222" actuatorfrcrange="-25 25" axis="1 0 0"/>
                  <geom size="0.0319016 0.0498308" pos="0.1748 -0.00429226 0.0154136" quat="0.417144 -0.46509 0.590866 -0.510451" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
                  <geom size="0.0319016 0.0498308" pos="0.1748 -0.00429226 0.0154136" quat="0.417144 -0.46509 0.590866 -0.510451" type="capsule" rgba="0.7 0.7 0.7 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
        <body name="right_shoulder_pitch_link" pos="0.0039563 -0.10021 0.23778" quat="0.990264 -0.139201 1.38722e-05 9.86868e-05">
          <inertial pos="0 -0.035892 -0.011628" quat="0.68225 -0.326267 0.0130458 0.654152" mass="0.718" diaginertia="0.000465864 0.000432842 0.000406394"/>
          <joint name="right_shoulder_pitch_joint" range="-3.0892 2.6704" actuatorfrcrange="-25 25" axis="0 1 0"/>
          <geom size="0.0321965 0.0358354 0.0482522" pos="0.000227849 -0.0294593 -0.00350254" quat="-0.0267338 0.0157648 0.326535 0.944675" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
          <geom size="0.03 0.025" pos="0 -0.04 -0.01" quat="0.707107 0 0.707107 0" type="cylinder" rgba="0.7 0.7 0.7 1"/>
          <body name="right_shoulder_roll_link" pos="0 -0.038 -0.013831" quat="0.990268 0.139172 0 0">
            <inertial pos="-0.000227 -0.00727 -0.063243" quat="0.712604 -0.00710317 -0.0196223 0.701256" mass="0.643" diaginertia="0.000691311 0.000618011 0.000388977"/>
            <joint name="right_shoulder_roll_joint" range="-2.2515 1.5882" actuatorfrcrange="-25 25" axis="1 0 0"/>
            <geom size="0.0344927 0.046436 0.0572078" pos="-0.00179855 -0.00385785 -0.0183063" quat="0.696058 -0.166827 0.0730302 -0.694506" type="box" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
            <geom size="0.03 0.015" pos="-0.004 -0.006 -0.053" type="cylinder" rgba="0.7 0.7 0.7 1"/>
            <body name="right_shoulder_yaw_link" pos="0 -0.00624 -0.1032">
              <inertial pos="0.010773 0.002949 -0.072009" quat="0.687134 -0.0679942 -0.0964829 0.716879" mass="0.734" diaginertia="0.00106187 0.00103217 0.000400661"/>
              <joint name="right_shoulder_yaw_joint" range="-2.618 2.618" actuatorfrcrange="-25 25"/>
              <geom size="0.0398077 0.0346237" pos="0.00631957 0.000537097 -0.0409903" quat="-0.161853 0.959798 -0.228241 0.0223031" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
              <geom size="0.0398077 0.0346237" pos="0.00631957 0.000537097 -0.0409903" quat="-0.161853 0.959798 -0.228241 0.0223031" type="capsule" rgba="0.7 0.7 0.7 1"/>
              <body name="right_elbow_link" pos="0.015783 0 -0.080518">
                <inertial pos="0.064956 -0.004454 -0.010062" quat="0.388129 0.388821 0.636132 0.541765" mass="0.6" diaginertia="0.000443035 0.000421612 0.000259353"/>
                <joint name="right_elbow_joint" range="-1.0472 2.0944" actuatorfrcrange="-25 25" axis="0 1 0"/>
                <geom size="0.0326191 0.0340772" pos="0.0396741 -0.0117001 -0.0067696" quat="0.386669 0.436521 0.624415 0.519656" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
                <geom size="0.0326191 0.0340772" pos="0.0396741 -0.0117001 -0.0067696" quat="0.386669 0.436521 0.624415 0.519656" type="capsule" rgba="0.7 0.7 0.7 1"/>
                <body name="right_wrist_roll_rubber_hand" pos="0.1 -0.00188791 -0.01">
                  <inertial pos="0.107947 -0.00163512 0.00202245" quat="0.516933 0.48416 0.504265 0.494051" mass="0.356929" diaginertia="0.00200292 0.0019426 0.000195232"/>
                  <joint name="right_wrist_roll_joint" range="-1.97222 1.97222" actuatorfrcrange="-25 25" axis="1 0 0"/>
                  <geom size="0.0319094 0.0496235" pos="0.174992 0.00432893 0.015364" quat="0.51043 -0.59096 0.464931 -0.417213" type="capsule" contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1" density="0"/>
                  <geom size="0.0319094 0.0496235" pos="0.174992 0.00432893 0.015364" quat="0.51043 -0.59096 0.464931 -0.417213" type="capsule" rgba="0.7 0.7 0.7 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="left_hip_pitch_joint" joint="left_hip_pitch_joint"/>
    <general name="left_hip_roll_joint" joint="left_hip_roll_joint"/>
    <general name="left_hip_yaw_joint" joint="left_hip_yaw_joint"/>
    <general name="left_knee_joint" joint="left_knee_joint"/>
    <general name="left_ankle_pitch_joint" joint="left_ankle_pitch_joint"/>
    <general name="left_ankle_roll_joint" joint="left_ankle_roll_joint"/>
    <general name="right_hip_pitch_joint" joint="right_hip_pitch_joint"/>
    <general name="right_hip_roll_joint" joint="right_hip_roll_joint"/>
    <general name="right_hip_yaw_joint" joint="right_hip_yaw_joint"/>
    <general name="right_knee_joint" joint="right_knee_joint"/>
    <general name="right_ankle_pitch_joint" joint="right_ankle_pitch_joint"/>
    <general name="right_ankle_roll_joint" joint="right_ankle_roll_joint"/>
    <general name="waist_yaw_joint" joint="waist_yaw_joint"/>
    <general name="left_shoulder_pitch_joint" joint="left_shoulder_pitch_joint"/>
    <general name="left_shoulder_roll_joint" joint="left_shoulder_roll_joint"/>
    <general name="left_shoulder_yaw_joint" joint="left_shoulder_yaw_joint"/>
    <general name="left_elbow_joint" joint="left_elbow_joint"/>
    <general name="left_wrist_roll_joint" joint="left_wrist_roll_joint"/>
    <general name="right_shoulder_pitch_joint" joint="right_shoulder_pitch_joint"/>
    <general name="right_shoulder_roll_joint" joint="right_shoulder_roll_joint"/>
    <general name="right_shoulder_yaw_joint" joint="right_shoulder_yaw_joint"/>
    <general name="right_elbow_joint" joint="right_elbow_joint"/>
    <general name="right_wrist_roll_joint" joint="right_wrist_roll_joint"/>
  </actuator>

  <sensor>
    <gyro site="imu_in_torso" name="imu-torso-angular-velocity" cutoff="34.9" noise="0.0005"/>
    <accelerometer site="imu_in_torso" name="imu-torso-linear-acceleration" cutoff="157" noise="0.01"/>
    <gyro site="imu_in_pelvis" name="imu-pelvis-angular-velocity" cutoff="34.9" noise="0.0005"/>
    <accelerometer site="imu_in_pelvis" name="imu-pelvis-linear-acceleration" cutoff="157" noise="0.01"/>
  </sensor>
</mujoco>
