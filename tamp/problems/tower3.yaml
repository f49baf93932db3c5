# A harder stack task: build a three-block tower (blue at the bottom, then red, then green)
# around a taller obstacle. The blocks are spread over both sides of the y = 0 line and the
# 14 cm box stands on that line between them, so building the tower usually means carrying
# blocks over or around it.

name: tower3
domain: stack
episode_time_limit_s: 60  # longest executed plan (motion time), seconds

camera:
  target: [-0.45, 0.0, 0.25]
  distance: 0.7
  pitch_deg: -45
  yaw_deg: -90
  fov_y_deg: 40

robot:
  start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]
  start_q_jitter: 0.25
  start_gripper: 0.085

# Three 5 cm cubes on distinct spots of the same 3 x 4 grid as stack_obstacle.
blocks:
  size: 0.05
  colors: [red, blue, green]   # palette names
  spots:
    x: [-0.54, -0.46, -0.38]
    y: [-0.2, -0.1, 0.1, 0.2]
  jitter_xy: 0.01
  yaw_range: [-0.1, 0.1]

# A taller 8 x 8 x 14 cm box on the y = 0 line between the two block columns. Its footprint is
# the same as stack_obstacle's, so it cannot touch a block (2 mm clearance in the worst case).
obstacles:
  - name: obstacle
    size: [0.08, 0.08, 0.14]
    spots: [[-0.54, 0.0], [-0.46, 0.0], [-0.38, 0.0]]
    jitter_xy: 0.01
    yaw_range: [-0.3, 0.3]

goal:
  tower: [blue, red, green]    # bottom to top: red on blue, green on red
