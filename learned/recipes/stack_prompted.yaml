# The shipped colour-agnostic stacking model (learned/weights/stack_prompted/): every setting of its
# training command. Data (learned/weights/stack_prompted/MODEL_CARD.md):
#   python -m tamp.datagen problems/stack_obstacle.yaml --trials 6000 --out data/stack_obstacle --seed 0
#   python -m tamp.datagen problems/stack_random.yaml --trials 6000 --out data/stack_random --seed 0 --expert goal_bias=0.8
# Training: python -m learned.train data/stack_obstacle data/stack_random --out runs/stack --recipe stack_prompted
config: fast
steps: 5000
seed: 0
set:
  object_yaw: true
  w_image_change: 0.3
  w_latent: 0.5
  arm_yaw_period: 0.5
  w_block_yaw: 1.0
  w_foot: 1.0
  w_anchor: 5
  object_height: true
  camera_anchor: true
  w_height: 5
# The datasets (python -m learned.build stack_prompted makes them, trains and exports, resuming each stage):
data:
  - problem: problems/stack_obstacle.yaml
    trials: 6000
    seed: 0
  - problem: problems/stack_random.yaml
    trials: 6000
    seed: 0
    expert: {goal_bias: 0.8}
