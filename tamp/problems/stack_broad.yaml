# The scenes users write on the one table, as a distribution: 4 to 6 blocks anywhere the arm reaches and
# the camera sees, at any yaw, in colours drawn from a palette, among 0 to 2 boxes of any size up to
# 10 x 10 x 18 cm (tall blockers beside the blocks, towers built around boxes), with a goal drawn per
# world: any stack of two or three, one or two random pairs, or a random tower of three or four.
# It is stack_random widened to what users bring (more blocks, taller and more boxes, taller towers);
# the data the learned models are fine-tuned on to plan beyond their first training worlds.
#
# Held-out colours: `held_out_colors` are never drawn for a training world (the default split, which
# `python -m tamp.datagen` uses); a held-out world (`--split test`) has at least one of them.
#
# Units: metres and radians, except the camera angles, which are in degrees. The robot base sits at the
# world origin; the table (1.2 m x 1.2 m, centred 0.3 m in front of the base, top at z = 0) and the
# camera are those of stack_obstacle.yaml.

name: stack_broad
domain: stack
episode_time_limit_s: 90  # longest executed plan (motion time), seconds: a four-block tower takes three picks and places

robot:
  start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]
  start_q_jitter: 0.25
  start_gripper: 0.085

blocks:
  size: 0.05
  count: [4, 6]           # stack_random has 3 to 5
  colors: [red, green, blue, yellow, orange, purple, white, black]
  held_out_colors: [cyan, magenta]
  # as stack_random: centres in the part of the table the camera sees and the arm reaches from above
  area:
    x: [-0.56, -0.26]
    y: [-0.22, 0.22]
    reach: [0.30, 0.65]
  min_spacing: 0.09        # the open fingers (8.5 cm) fit between two blocks side by side
  yaw_range: [-3.14159, 3.14159]

obstacles:
  count: [0, 2]
  size_min: [0.04, 0.04, 0.05]
  size_max: [0.10, 0.10, 0.18]
  area:
    x: [-0.60, -0.24]
    y: [-0.26, 0.26]
    reach: [0.25, 0.70]
  clearance: 0.04
  yaw_range: [-3.14159, 3.14159]

goal:
  one_of:
    - any_stack: 2
    - any_stack: 3
    - random_on: 1
    - random_on: 2
    - random_tower: 3
    - random_tower: 4
