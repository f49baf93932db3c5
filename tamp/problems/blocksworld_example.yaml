# A blocks world after drake-tamp's: four tables 0.4 x 0.75 m around the robot (top at 0.325 m, centred
# 0.6 m away at +x, -x, +y and -y), 4.5 cm blocks that start stacked, and a movable 4.5 x 4.5 x 10 cm
# blocker. Goal: the start stack (red on green on blue) rebuilt upside down on the +y table.

name: blocksworld_example
episode_time_limit_s: 60

surfaces:                  # no `table` key: these are the only supports
  - {name: table_px, size: [0.4, 0.75, 0.05], center_xy: [0.6, 0.0], top_z: 0.325}
  - {name: table_nx, size: [0.4, 0.75, 0.05], center_xy: [-0.6, 0.0], top_z: 0.325}
  - {name: table_py, size: [0.4, 0.75, 0.05], center_xy: [0.0, 0.6], top_z: 0.325, yaw: 1.5707963}
  - {name: table_ny, size: [0.4, 0.75, 0.05], center_xy: [0.0, -0.6], top_z: 0.325, yaw: 1.5707963}

robot:
  start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]

blocks:
  - {name: blue, color: blue, size: 0.045, on: table_nx, position: [-0.5, 0.1]}
  - {name: green, color: green, size: 0.045, on: blue}     # xy: that of the block below
  - {name: red, color: red, size: 0.045, on: green}
  - {name: blocker0, color: grey, size: [0.045, 0.045, 0.1], on: table_nx, position: [-0.5, -0.1]}

goal:
  on: [[blue, red], [green, blue], [red, table_py]]   # reversed, on the +y table
