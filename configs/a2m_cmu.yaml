# The shipped CMU generator (`--checkpoint cmu`): the HumanAct12 model's stage-1 recipe
# (Action2Motion + initial pose generator + GCN decoder, lr 1e-3 cosine, KL 1e-4) on the CMU
# 8-action set, 100-frame windows, positions / 20 (PROTOCOL §1), then a second phase with
# GlocalNet's motion-flow term. One command (about 2.8 hours here):
#   motiongen train --config configs/a2m_cmu.yaml
# The shipped weights are phase 2's; its config.json records both runs (tests/test_recipes.py).
# Rules and outcomes of each phase, and the phases tried and not shipped: docs/experiments.md.
data:
  path: ${MOTIONGEN_DATA}/cmu_a2m
  length: 100
  scale: 0.05
model:
  name: a2m
  hidden: 128
  latent: 30
  kl_weight: 1.0e-4
  own_prediction_ratio: 0.6
  initial_pose_generator: true
  decoder: gcn
  gcn_features: 32
train:
  batch_size: 128
  lr: 1.0e-3
  schedule: cosine
  warmup_steps: 100
  grad_clip: 1.0
  log_every: 50
  ckpt_every: 500
  threads: 1
  out_dir: runs/a2m_cmu
phases:
  - name: stage1  # 119.1 min (1 process x 1 thread, beside other runs)
    train: {steps: 6000, seed: 0, eval_every: 1000, eval_evaluator: cmu}
  - name: stage3  # motion-flow weight 1, lr 5e-4; 49.6 min (1 process x 2 threads); the shipped weights
    model: {velocity_weight: 1.0}
    train: {steps: 3500, lr: 5.0e-4, seed: 2, eval_every: 0, threads: 2}
