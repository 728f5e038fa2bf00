# The protocol's evaluator (PROTOCOL §1) trained on all HumanAct12 clips: random 60-frame windows,
# no mirroring. Reproduces src/motiongen/pretrained/evaluator_humanact12 (23.0 min here):
#   motiongen train --config configs/evaluator_humanact12.yaml
# `train.seed=N` gives the other evaluators docs/results.md reports under (seeds 1 and 2 are shipped:
# evaluator_humanact12_seed1.yaml, evaluator_humanact12_seed2.yaml).
data:
  path: ${MOTIONGEN_DATA}/humanact12
  length: 60
  scale: 1.0
  mirror: false
model:
  name: evaluator
  hidden: 128
  layers: 2
  features: 30
train:
  steps: 5000
  batch_size: 128
  lr: 1.0e-3
  schedule: cosine
  warmup_steps: 50
  grad_clip: 1.0
  log_every: 50
  ckpt_every: 500
  threads: 1
  out_dir: runs/evaluator_humanact12
