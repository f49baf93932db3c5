# Mobile-robot navigation (after Paxton et al.'s Husky on a construction site): drive a Husky-sized
# base to a standoff pose facing one of four objects in a cluttered yard.
#
# The four objects (a barrel, a barricade, a construction pylon, a block) and the clutter boxes get
# random positions and yaws, and the robot a random start, afresh for every seed
# (tamp.problem.load_problem(path, seed)). An overhead 64x64 camera sees the whole yard.
# Units: metres and radians, except the camera angles and facing_tol_deg, which are in degrees.

name: navigate
domain: navigate
episode_time_limit_s: 30  # longest executed plan (the arm's or base's motion time), seconds

yard:
  size: [8.0, 8.0]        # centred at the origin; the base's centre stays inside it
  color: [0.42, 0.47, 0.36]

# Straight down from 11.5 m: the 40 deg view spans ~8.4 m. yaw 0 puts world +x to the image's right.
camera:
  target: [0.0, 0.0, 0.0]
  distance: 11.5
  pitch_deg: -90
  yaw_deg: 0
  fov_y_deg: 40
  width: 64
  height: 64

robot:
  size: [0.99, 0.67, 0.39]   # Clearpath Husky A200 footprint and height
  wheel_radius: 0.165
  turning_radius: 0.5        # Reeds-Shepp curves (it may reverse)
  # start: [x, y, yaw]       # fixed start; without it the start is sampled clear of everything

# Each object: shape (cylinder, box or cone), size [sx, sy, height] (sx = sy = diameter for
# cylinders and cones), colour; optionally position [x, y] and yaw to fix it.
objects:
  barrel:    {shape: cylinder, size: [0.6, 0.6, 0.9], color: [0.10, 0.30, 0.90]}
  barricade: {shape: box, size: [1.2, 0.25, 0.8], color: [0.95, 0.95, 0.95]}
  pylon:     {shape: cone, size: [0.5, 0.5, 0.75], color: [1.00, 0.45, 0.05]}
  block:     {shape: box, size: [0.5, 0.5, 0.5], color: [0.80, 0.12, 0.12]}

# Boxes in the way, each sized within [size_min, size_max], clear of the objects' close
# surroundings and of the robot's start (they may block some standoff directions). Boxes given
# pose by pose go under `boxes: [{size: [sx, sy, sz], position: [x, y], yaw: 0.3}, ...]`
# (what `python -m tamp.solve --scene-out` writes), before the `count` sampled ones.
clutter:
  count: 4
  size_min: [0.3, 0.3, 0.3]
  size_max: [0.9, 0.9, 0.8]
  color: [0.45, 0.30, 0.15]

# A standoff pose: the base's centre `gap` m beyond its front half-length and the object's
# bounding circle, heading at the object's centre; reached within the tolerances.
standoff:
  gap: 0.4
  distance_tol: 0.2
  facing_tol_deg: 11.5

goal:
  investigate: barrel
