# Platform ALOHA-class: two ViperX 300 6DOF-class (Trossen/Interbotix vx300s) arms
# facing each other across a small table, parallel-jaw grippers and a stereo camera
# above the table's front edge. The schema is robots/description.py; this file builds
# both the MuJoCo model (runtime/sim/mjcf.py) and the pinocchio model
# (runtime/motion/kinematics.py). World frame: origin at the table-top centre, z up
# (as for P1, so a P1 demo's TCP poses are poses in the same table frame). Units: m,
# rad, s, kg, N.
#
# Vendor data (the vx300s URDF, interbotix_xsarm_descriptions, as the MuJoCo
# Menagerie/lerobot trossen_vx300s MJCF carries it; the same offsets as the
# modern_robotics M/Slist of interbotix mr_descriptions.py: shoulder axis 0.12705 m
# above the base, elbow at +0.05955 m forward / +0.3 m up from it, wrist_angle
# 0.3 m past the elbow, wrist_rotate 0.069744 m past wrist_angle, the gripper's pinch
# point 0.1 m past wrist_rotate): the joint chain (waist z, shoulder y, elbow y,
# forearm_roll x, wrist_angle y, wrist_rotate x; at q = 0 the upper arm stands up and
# the forearm points along the base x), the joint offsets, the joint limits and the
# link masses. The pinch point's 0.1 m past wrist_rotate is split 0.02 (flange, so
# the last link has a body to draw) + 0.08 (the TCP offset): the forward kinematics
# to the pinch point are the vendor's.
# Assumed, not vendor data:
# - the velocity, acceleration limits and position gains are P1's (the URDF rates
#   every joint at pi rad/s; the real arm's Dynamixel servos are not modelled);
# - the gripper: the vx300s's own gripper (sliding fingers, 42-114 mm between the
#   finger links) is replaced by P1's parallel-jaw class (same finger travel, force,
#   pads and friction) with a shorter palm and fingers so that its pinch point is the
#   vx300s's: 60 mm from the pads' centre back to the palm bridge (P1's: 70 mm); its
#   palm + bridge (2 x 0.125 kg) and fingers (0.035 kg) weigh what the vx300s's
#   gripper_link and finger links do;
# - the links are capsules of one radius (3 cm, 2.4 cm past the elbow) and the base
#   a cylinder, not the vendor's meshes;
# - the mounts: ALOHA's bases stand 0.938 m apart on the table (the ALOHA/ACT sim
#   puts them at +-0.469 m); here at y = +-0.469 m on the table top (z = 0; the shared
#   table is 0.9 m wide, so the base centres stand 1.9 cm past its edge), each base's x
#   axis pointing at the other arm, and 0.15 m behind the P1 tasks' object line
#   (x = -0.15; the demos' objects sit at x = 0.06): with the bases on that line the
#   arm reaches the objects with its wrist straight (wrist_angle near 0, where
#   forearm_roll and wrist_rotate are one axis), and the demos' paths flip the wrist;
#   from 0.15 m behind it the forearm meets the tool at about 90 deg (of the mounts
#   tried, x = -0.05 .. -0.3 m, z = 0 .. 0.05 m, the one whose demos and trial
#   squares the arms follow best). The objects are not scaled or moved: the P1
#   tasks' own placements and jitter are used.
# - the camera rig: a ZED-class stereo pair (12 cm baseline) at P1's camera pose
#   (ALOHA's cam_high is a single RGB camera on the frame above the table); the camera
#   names are P1's, so the runtime observes with `scene` and realistic perception
#   matches it with `scene_right` on every platform.
name: aloha
description: ALOHA-class platform, two ViperX 300 6DOF-class arms facing each other across a small table
control_period_s: 0.02
# Homes: P1's home TCP poses (0.06, +-0.30, 0.28), tool pointing at the table centre,
# each solved on the branch from which the shared tasks' demos run without a wrist flip
# (forearm_roll and wrist_angle near +-pi/2); the arms stand at the table's ends, outside
# the camera's view of the objects. The wrist_rotate the demos start from is fixed by
# the branch and the flange (below): the right arm starts at -2.09 rad, so that
# unscrew's cap turn (+2.7 rad) fits the URDF's +-pi; pouring's bottle tilt (-2.0 rad)
# then does not, and pouring fails with the named planning error. Mounted the other way
# round (flange rpy [0, pi/2, 0], right home wrist_rotate +1.05), pouring runs and
# unscrew and unscrew_pouring fail instead. Both need the right wrist_rotate to span
# 4.7 rad from a start near -1.1 rad, which neither branch of the P1 home gives at any
# of the mounts tried.
arms:
  left:
    base: {xyz: [-0.15, 0.469, 0.0], rpy: [0.0, 0.0, -1.5707963268]}
    home_rad: [1.575, -0.362, 0.879, -1.569, 1.574, -1.054]
  right:
    base: {xyz: [-0.15, -0.469, 0.0], rpy: [0.0, 0.0, 1.5707963268]}
    home_rad: [-1.575, -0.364, 0.881, 1.568, 1.575, -2.087]
arm_model:
  link_radius_m: 0.03
  pedestal: {radius_m: 0.05, half_height_m: 0.035}
  joints:
    - {name: waist, origin: {xyz: [0.0, 0.0, 0.079]}, axis: [0, 0, 1],
       limit_rad: [-3.14158, 3.14158], velocity_rad_s: 2.0, accel_rad_s2: 6.0, kp: 3000.0, mass_kg: 0.799}
    - {name: shoulder, origin: {xyz: [0.0, 0.0, 0.04805]}, axis: [0, 1, 0],
       limit_rad: [-1.85005, 1.25664], velocity_rad_s: 2.0, accel_rad_s2: 6.0, kp: 3000.0, mass_kg: 0.793}
    - {name: elbow, origin: {xyz: [0.05955, 0.0, 0.3]}, axis: [0, 1, 0],
       limit_rad: [-1.76278, 1.6057], velocity_rad_s: 2.0, accel_rad_s2: 6.0, kp: 2000.0, mass_kg: 0.322}
    - {name: forearm_roll, origin: {xyz: [0.2, 0.0, 0.0]}, axis: [1, 0, 0],
       limit_rad: [-3.14158, 3.14158], velocity_rad_s: 2.5, accel_rad_s2: 8.0, kp: 800.0, mass_kg: 0.415}
    - {name: wrist_angle, origin: {xyz: [0.1, 0.0, 0.0]}, axis: [0, 1, 0],
       limit_rad: [-1.8675, 2.23402], velocity_rad_s: 2.5, accel_rad_s2: 8.0, kp: 800.0, mass_kg: 0.115}
    - {name: wrist_rotate, origin: {xyz: [0.069744, 0.0, 0.0]}, axis: [1, 0, 0],
       limit_rad: [-3.14158, 3.14158], velocity_rad_s: 2.5, accel_rad_s2: 8.0, kp: 500.0, mass_kg: 0.252}
  # The last body points along its x axis (the wrist_rotate axis): the flange turns the
  # tool z onto it; the tool y (the fingers' closing direction) is the body's -y, as the
  # vx300s's fingers slide along its y. Assumed: the gripper sits on the flange turned
  # half a turn about its axis (a parallel-jaw gripper is the same gripper either way;
  # the half turn moves the wrist_rotate every demo pose needs by pi, see the homes).
  flange: {xyz: [0.02, 0.0, 0.0], rpy: [3.1415926536, -1.5707963268, 0.0]}
# P1's parallel-jaw gripper class, shortened to the vx300s's pinch point (see above).
gripper:
  type: parallel_jaw
  tcp_offset_m: 0.080
  finger_travel_m: 0.055
  open_m: 0.055
  closed_m: 0.0
  force_n: 15.0
  finger_kp: 3000.0
  finger_damping: 20.0
  pad_friction: 1.6
  palm: {radius_m: 0.03, half_length_m: 0.004, bridge_half_m: [0.02, 0.075, 0.004], mass_kg: 0.125}
  finger: {half_m: [0.012, 0.006, 0.03], closing_offset_m: 0.012, tcp_offset_m: -0.015, mass_kg: 0.035}
  pad: {half_m: [0.012, 0.003, 0.025], closing_offset_m: 0.003, tcp_offset_m: 0.0, mass_kg: 0.01}
# The stereo pair at P1's camera pose, over the table's +x edge between the arms.
camera_rigs:
  - name: cam_high
    pos: [0.80, 0.0, 0.95]
    look_at: [0.02, 0.0, 0.0]
    cameras:
      - {name: scene, fovy_deg: 55.0, width: 640, height: 480}
      - {name: scene_right, offset: {xyz: [0.12, 0.0, 0.0]}, fovy_deg: 55.0, width: 640, height: 480}
    stereo: {left: scene, right: scene_right}
