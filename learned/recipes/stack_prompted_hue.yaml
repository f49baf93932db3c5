# stack_prompted's recipe with hue augmentation: three samples in four are shown with their images and
# prompts turned alike by a random hue rotation (learned.augment), so the prompt match reads colours the
# palette never had. Same data as stack_prompted.yaml.
# Training: python -m learned.train data/stack_obstacle data/stack_random --out runs/stack_hue --recipe stack_prompted_hue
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
  hue_augment: 0.75
# The datasets (python -m learned.build stack_prompted_hue makes them, trains and exports, resuming each stage):
data:
  - problem: problems/stack_obstacle.yaml
    trials: 6000
    seed: 0
  - problem: problems/stack_random.yaml
    trials: 6000
    seed: 0
    expert: {goal_bias: 0.8}
