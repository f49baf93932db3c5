# The scene of problems/navigate.yaml at seed 7, every pose given (python -m tamp.solve --scene-out).
name: navigate
domain: navigate
episode_time_limit_s: 30.0
yard:
  size: [8.0, 8.0]
  color: [0.42, 0.47, 0.36, 1.0]
camera:
  target: [0.0, 0.0, 0.0]
  distance: 11.5
  pitch_deg: -90.0
  yaw_deg: 0.0
  fov_y_deg: 40.0
  width: 64
  height: 64
robot:
  size: [0.99, 0.67, 0.39]
  wheel_radius: 0.165
  turning_radius: 0.5
  start: [-0.021274996883464237, -1.7180579719445872, -3.0674886055886197]
objects:
  barrel:
    shape: cylinder
    size: [0.6, 0.6, 0.9]
    color: [0.1, 0.3, 0.9, 1.0]
    position: [0.8506491729117354, 2.7010538465931138]
    yaw: 1.7321842783482628
  barricade:
    shape: box
    size: [1.2, 0.25, 0.8]
    color: [0.95, 0.95, 0.95, 1.0]
    position: [-1.6966353668387542, -1.2338203044496914]
    yaw: 2.3471055195601043
  pylon:
    shape: cone
    size: [0.5, 0.5, 0.75]
    color: [1.0, 0.45, 0.05, 1.0]
    position: [-3.4136693984975346, 2.2164760868410873]
    yaw: 1.8665422699470895
  block:
    shape: box
    size: [0.5, 0.5, 0.5]
    color: [0.8, 0.12, 0.12, 1.0]
    position: [2.792059360309949, 0.8648975223755455]
    yaw: 0.08870378968601944
clutter:
  boxes:
  - size: [0.4154412863911864, 0.7152192725291036, 0.4003033619934976]
    position: [-0.8575219716227034, -3.2618945023605708]
    yaw: 2.073751046558306
  - size: [0.5276677029301875, 0.8872487306467332, 0.5949958465053051]
    position: [0.6689666960760481, 0.8787208124637229]
    yaw: 1.1086695793727674
  - size: [0.5579981171406978, 0.6117088919267154, 0.7754690977909249]
    position: [-1.6364381133596664, 2.011295620802946]
    yaw: 1.1088012509715126
  - size: [0.3304224331633623, 0.42774491698520356, 0.7577321985619541]
    position: [2.3333866014994076, -2.6587012212768553]
    yaw: 0.6520628470643466
  count: 0
  color: [0.45, 0.3, 0.15, 1.0]
standoff: {gap: 0.4, distance_tol: 0.2, facing_tol_deg: 11.5}
goal: {investigate: barrel}
