# Platform P1: two Aubo-i5-class 6-DoF arms on opposite sides of a table
# (contralateral), parallel-jaw grippers with friction pads, one calibrated
# third-person camera. This file is the single source of truth for the MuJoCo
# model (runtime/sim/mjcf.py) and the pinocchio model (runtime/motion/kinematics.py);
# the schema is robots/description.py.
# World frame: origin at the table-top centre, z up. Units: m, rad, s, kg, N.
name: p1
description: Contralateral dual-arm platform, two Aubo-i5-class arms (~880 mm reach)
control_period_s: 0.02
# Mounts: each arm's base pose in its parent frame (here the world; a platform may
# name fixed frames under `frames:`, e.g. a torso, and mount arms and rigs on them).
arms:
  left:
    base: {xyz: [0.0, 0.80, 0.0], rpy: [0.0, 0.0, 3.14159265]}
    home_rad: [-0.25, -1.87, 2.22, -0.35, 1.32, -1.5708]
  right:
    base: {xyz: [0.0, -0.80, 0.0], rpy: [0.0, 0.0, 0.0]}
    home_rad: [-0.71, -1.87, 2.22, -0.35, 0.86, 1.5708]
# The arm model shared by both arms. Each joint's origin places the child body
# in its parent body's frame; the axis is expressed in the child frame.
arm_model:
  link_radius_m: 0.045
  pedestal: {radius_m: 0.07, half_height_m: 0.06}
  joints:
    - {name: shoulder_pan, origin: {xyz: [0.0, 0.0, 0.122], rpy: [0.0, 0.0, 1.5708]}, axis: [0, 0, 1],
       limit_rad: [-3.05, 3.05], velocity_rad_s: 2.0, accel_rad_s2: 6.0, kp: 3000.0, mass_kg: 3.0}
    - {name: shoulder_lift, origin: {xyz: [0.0, 0.1405, 0.0], rpy: [0.0, 1.5708, 0.0]}, axis: [0, 1, 0],
       limit_rad: [-3.05, 3.05], velocity_rad_s: 2.0, accel_rad_s2: 6.0, kp: 3000.0, mass_kg: 5.0}
    - {name: elbow, origin: {xyz: [0.0, -0.1215, 0.408], rpy: [0.0, 0.0, 0.0]}, axis: [0, 1, 0],
       limit_rad: [-2.8, 2.8], velocity_rad_s: 2.0, accel_rad_s2: 6.0, kp: 2000.0, mass_kg: 3.0}
    - {name: wrist_1, origin: {xyz: [0.0, 0.0, 0.376], rpy: [0.0, 1.5708, 0.0]}, axis: [0, 1, 0],
       limit_rad: [-3.05, 3.05], velocity_rad_s: 2.5, accel_rad_s2: 8.0, kp: 800.0, mass_kg: 1.2}
    - {name: wrist_2, origin: {xyz: [0.0, 0.1025, 0.0], rpy: [0.0, 0.0, 0.0]}, axis: [0, 0, 1],
       limit_rad: [-3.05, 3.05], velocity_rad_s: 2.5, accel_rad_s2: 8.0, kp: 800.0, mass_kg: 1.2}
    - {name: wrist_3, origin: {xyz: [0.0, 0.0, 0.1025], rpy: [0.0, 0.0, 0.0]}, axis: [0, 1, 0],
       limit_rad: [-3.05, 3.05], velocity_rad_s: 2.5, accel_rad_s2: 8.0, kp: 500.0, mass_kg: 0.6}
  # Flange in the last body's frame; the tool frame has z along the approach
  # direction and y along the finger closing direction.
  flange: {xyz: [0.0, 0.094, 0.0], rpy: [-1.5708, 0.0, 0.0]}
# The gripper type on both flanges. Boxes are half sizes; a jaw box sits at
# +-closing_offset_m along the tool y and tcp_offset_m along the tool z from the TCP.
gripper:
  type: parallel_jaw
  tcp_offset_m: 0.150
  finger_travel_m: 0.055
  open_m: 0.055
  closed_m: 0.0
  force_n: 15.0
  finger_kp: 3000.0
  finger_damping: 20.0
  pad_friction: 1.6
  palm: {radius_m: 0.035, half_length_m: 0.02, bridge_half_m: [0.025, 0.085, 0.02], mass_kg: 0.3}
  finger: {half_m: [0.012, 0.006, 0.045], closing_offset_m: 0.012, tcp_offset_m: -0.03, mass_kg: 0.05}
  pad: {half_m: [0.012, 0.003, 0.025], closing_offset_m: 0.003, tcp_offset_m: 0.0, mass_kg: 0.01}
# Camera rigs: each a rigid mount (pose from pos + look_at) of one or more cameras,
# each camera offset in the rig's optical frame (x right, y down, z forward); a
# stereo pair is two cameras at offset xyz [-b/2, 0, 0] and [b/2, 0, 0].
camera_rigs:
  - name: third_person
    pos: [0.80, 0.0, 0.95]
    look_at: [0.02, 0.0, 0.0]
    # A ZED-class stereo pair (12 cm baseline, the paper's P1 has a third-person stereo
    # camera): `scene` is the left, reference view; realistic perception matches it with
    # `scene_right` (OpenCV SGBM), the oracle reads `scene`'s depth buffer.
    cameras:
      - {name: scene, fovy_deg: 55.0, width: 640, height: 480}
      - {name: scene_right, offset: {xyz: [0.12, 0.0, 0.0]}, fovy_deg: 55.0, width: 640, height: 480}
    stereo: {left: scene, right: scene_right}
