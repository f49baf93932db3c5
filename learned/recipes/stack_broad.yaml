# stack_prompted_hue's recipe with the wider user scenes of problems/stack_broad.yaml as a third dataset: 4-6
# blocks, up to two boxes up to 18 cm tall, towers of up to four, any stack of three. The default stacking model
# (stack_hue) fails one step off its training worlds (a 15 cm box beside a three-block tower; seven blocks);
# this is the data for that step. Fine-tuning stack_hue on it (2026-12-25, this 2-core CPU):
#   python -m tamp.datagen problems/stack_broad.yaml --trials 3000 --out data/stack_broad --seed 0 --workers 1 --expert goal_bias=0.8
#   python -m tamp.datagen problems/stack_obstacle.yaml --trials 1000 --out data/stack_obstacle --seed 0 --workers 1
#   python -m learned.train data/stack_broad data/stack_obstacle --out runs/stack_broad --recipe stack_broad
#       --init learned/weights/stack_hue/model.pt --steps 1500 --threads 1
# As run: stack_broad 3,000 trials, 627 successes (20.9%), 27,255 frames, 29.6 min; stack_obstacle 1,000 trials,
# 384 successes, 5,827 frames; 1,500 steps in 3,068 s (15.7 samples/s, one thread beside other work), held-out
# loss 9.31. Measured against stack_hue in docs/learned-models.md ("Wider user scenes").
# From scratch, `python -m learned.build stack_broad` makes the three datasets below, trains and exports.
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
data:
  - problem: problems/stack_obstacle.yaml
    trials: 6000
    seed: 0
  - problem: problems/stack_random.yaml
    trials: 6000
    seed: 0
    expert: {goal_bias: 0.8}
  - problem: problems/stack_broad.yaml
    trials: 3000
    seed: 0
    expert: {goal_bias: 0.8}
