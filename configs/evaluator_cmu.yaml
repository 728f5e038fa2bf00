# The protocol's evaluator on the CMU 8-action set: 100-frame windows, positions / 20, in two
# phases (the second raised its accuracy on real clips from 0.905 to 0.933; docs/experiments.md).
# Reproduces src/motiongen/pretrained/evaluator_cmu (40 min here):
#   motiongen train --config configs/evaluator_cmu.yaml
data:
  path: ${MOTIONGEN_DATA}/cmu_a2m
  length: 100
  scale: 0.05
  mirror: false
model:
  name: evaluator
  hidden: 128
  layers: 2
  features: 30
train:
  batch_size: 128
  lr: 1.0e-3
  schedule: cosine
  warmup_steps: 50
  grad_clip: 1.0
  log_every: 50
  ckpt_every: 500
  threads: 1
  out_dir: runs/evaluator_cmu
phases:
  - name: stage1  # 23.3 min
    train: {steps: 2000, seed: 0}
  - name: stage2  # 17.0 min
    train: {steps: 4000, lr: 5.0e-4, seed: 1}
