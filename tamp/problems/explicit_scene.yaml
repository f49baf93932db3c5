# A fixed scene (nothing is sampled; every seed gives the same problem): put red on blue.
# Three blocks stand on the table, with a box between red and blue that the arm has to
# carry the red block over or around.

name: explicit_scene
episode_time_limit_s: 30  # longest executed plan (motion time), seconds

robot:
  start_q: [0.30, -1.33, -1.80, -0.27, 1.50, 1.60]

# Explicit blocks: name, colour (palette name or RGB(A)), size, [x, y] on the table top, yaw.
blocks:
  - name: red
    color: red
    position: [-0.46, 0.15]
  - name: blue
    color: [0.15, 0.3, 0.85]
    position: [-0.46, -0.15]
    yaw: 0.2
  - name: green            # colour taken from the palette entry of the same name
    position: [-0.36, 0.15]

# An explicit 8 x 8 x 10 cm box between red and blue; its z defaults to resting on the table.
obstacles:
  - name: obstacle
    size: [0.08, 0.08, 0.10]
    position: [-0.46, 0.0]

goal:
  on: [red, blue]          # red on top of blue
