# The seed task with a Franka Emika Panda in place of the UR5: stack any two of four coloured blocks
# while avoiding an obstacle (stack_obstacle.yaml, the same table, blocks, obstacle and camera). The
# block layout, the obstacle's place and the arm's start are sampled afresh for every seed
# (tamp.problem.load_problem(path, seed)), so one file describes a whole distribution of scenes.
#
# Units: metres and radians, except the camera angles, which are in degrees. The robot base
# sits at the world origin; the table lies in front of it along -x.

name: stack_panda
domain: stack
episode_time_limit_s: 30  # longest executed plan (the arm's or base's motion time), seconds

# Table top at z = 0, 1.2 m x 1.2 m, centred 0.3 m in front of the robot base.
table:
  size: [1.2, 1.2, 0.05]
  center_xy: [-0.3, 0.0]
  top_z: 0.0
  color: [0.76, 0.65, 0.5]

# A small RGB camera looking down at the work area over the robot's shoulder.
camera:
  target: [-0.45, 0.0, 0.25]
  distance: 0.7
  pitch_deg: -45
  yaw_deg: -90
  fov_y_deg: 40
  width: 64
  height: 64

# The Panda (tamp/arm/panda.py), its base at the origin, starts near Franka's ready pose (its home: start_q
# left out), each joint moved by up to +-0.1 rad, with the hand fully open (0.08 m).
robot:
  model: panda
  start_q_jitter: 0.1
  start_gripper: 0.08

# Four 5 cm cubes, one per colour (each block is named after its colour). Each goes on a
# different spot of a 3 x 4 grid: three rows in x, and two columns of two spots on either
# side of the y = 0 line the obstacle sits on. Each block is then moved by up to 1 cm in x
# and in y and turned by up to 0.1 rad.
blocks:
  size: 0.05
  colors:
    red: [0.85, 0.12, 0.12]
    blue: [0.15, 0.3, 0.85]
    yellow: [0.95, 0.85, 0.1]
    green: [0.15, 0.7, 0.2]
  spots:
    x: [-0.54, -0.46, -0.38]
    y: [-0.2, -0.1, 0.1, 0.2]
  jitter_xy: 0.01
  yaw_range: [-0.1, 0.1]

# One 8 x 8 x 10 cm box, on one of seven spots: five along y = 0, between the two block
# columns, and two beyond the outer columns. Moved by up to 1 cm and turned by up to 0.3 rad.
# These spots keep at least 2 mm between the obstacle and any block whatever the sample
# (worst case: obstacle reaches |y| <= 0.0600, a block in the inner column starts at |y| >= 0.0626).
obstacles:
  - name: obstacle
    size: [0.08, 0.08, 0.10]
    spots: [[-0.62, 0.0], [-0.54, 0.0], [-0.46, 0.0], [-0.38, 0.0], [-0.30, 0.0], [-0.46, 0.30], [-0.46, -0.30]]
    jitter_xy: 0.01
    yaw_range: [-0.3, 0.3]

# Solved when any two blocks stand one on the other.
goal:
  any_stack: 2
