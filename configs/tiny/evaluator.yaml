data:
  path: ${MOTIONGEN_DATA}/humanact12
  length: 12
model:
  name: evaluator
  hidden: 16
  features: 8
train:
  steps: 6
  batch_size: 8
  lr: 1.0e-3
  log_every: 2
  ckpt_every: 3
  threads: 1
  out_dir: runs/tiny_evaluator
