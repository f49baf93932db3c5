# stack_prompted_hue's recipe with demonstrations that build three-block towers as a third dataset: the
# held-out tower3 worlds showed the hue model's places two levels up refined 0 of 202 times (their xy 4-9 cm
# off the target block), and tower3 is the one set it trails the geometric sampler on.
# The tower trials use a smaller execution noise (1.2 cm, not 1.8): at 1.8 cm, 1 of 50 built the tower with
# goal_bias 0.8 (0 of 50 without), at 1.2 cm 44% of the first 25.
# Run once (2026-12-21): places two levels up refined 10.8% (6.4% before), but tower3 stayed at 26/30 (kinematic)
# and yaw on stack_random got worse (67% of picks within 1.5 cm and 5 deg, 80% before); not shipped.
# docs/learned-models.md, "Tower demonstrations", has the figures.
# That run fine-tuned stack_hue: python -m learned.train data/stack_obstacle data/stack_random data/tower3
#   --out runs/stack_tower --recipe stack_tower --init learned/weights/stack_hue/model.pt --steps 2000 --threads 2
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
# The datasets (python -m learned.build stack_tower makes them, trains and exports, resuming each stage):
data:
  - problem: problems/stack_obstacle.yaml
    trials: 6000
    seed: 0
  - problem: problems/stack_random.yaml
    trials: 6000
    seed: 0
    expert: {goal_bias: 0.8}
  - problem: problems/tower3.yaml
    trials: 1500
    seed: 0
    expert: {goal_bias: 0.8, goal_xy_noise: 0.012}
