# A broader stacking distribution: 3 to 5 blocks anywhere in the part of the table the arm reaches
# and the camera sees, at any yaw, in colours drawn from a palette, among 0 to 2 obstacles of
# varied size and place, with a goal drawn per world (any two-block stack, a random pair, or a
# random three-block tower). Each world is rejection-sampled from the seed.
#
# Held-out colours. `held_out_colors` are never drawn for a training world (the default split,
# which `python -m tamp.datagen` uses); a held-out world (split "test": `--split test` of
# tamp.solve and benchmarks/solve.py, load_problem(path, seed, split="test")) has at least one of
# them, its other blocks drawn from the whole palette. Block names are the colour names, so a
# held-out world's plan reads pick(cyan); the label vocabulary lists every colour of the file.
#
# Units: metres and radians, except the camera angles, which are in degrees. The robot base sits
# at the world origin; the table (the default one: 1.2 m x 1.2 m, centred 0.3 m in front of the
# base, top at z = 0) and the camera are those of stack_obstacle.yaml.

name: stack_random
domain: stack
episode_time_limit_s: 60  # longest executed plan (motion time), seconds: a tower takes two picks and places

robot:
  start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]
  start_q_jitter: 0.25
  start_gripper: 0.085

blocks:
  size: 0.05
  count: [3, 5]            # blocks per world, drawn uniformly
  # training palette (palette names of tamp.schema.PALETTE; each block is named after its colour)
  colors: [red, green, blue, yellow, orange, purple, white, black]
  held_out_colors: [cyan, magenta]   # only in held-out ("test") worlds
  # Centres drawn uniformly in this box and kept 0.30-0.65 m from the base: the whole block stays in
  # the 64x64 camera image (its far edge is at x = -0.59 at y = 0, |y| = 0.26 there) and top-down
  # grasps stay well inside the UR5's reach.
  area:
    x: [-0.55, -0.27]
    y: [-0.20, 0.20]
    reach: [0.30, 0.65]
  min_spacing: 0.10        # m between block centres: the open fingers fit between any two blocks
  yaw_range: [-3.14159, 3.14159]

# Between 0 and 2 boxes, each side drawn between size_min and size_max, anywhere in the area at any
# yaw, at least `clearance` (footprint to footprint) from every block and from each other.
obstacles:
  count: [0, 2]
  size_min: [0.04, 0.04, 0.06]
  size_max: [0.10, 0.10, 0.16]
  area:
    x: [-0.58, -0.25]
    y: [-0.24, 0.24]
    reach: [0.25, 0.70]
  clearance: 0.04
  yaw_range: [-3.14159, 3.14159]

# One goal per world, chosen uniformly: any two blocks stacked, one random [top, bottom] pair, or a
# random three-block tower (bottom to top).
goal:
  one_of:
    - any_stack: 2
    - random_on: 1
    - random_tower: 3
