# Defaults of `motiongen evaluator train` (PROTOCOL §1): random windows of the real clips, no
# mirroring; the command fills in data.path, length and scale for the dataset.
data:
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
  out_dir: runs/evaluator
