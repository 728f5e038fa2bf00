# Smoke-test sizes: runs end to end in seconds on synthetic data.
data:
  path: ${MOTIONGEN_DATA}/humanact12
  length: 12
model:
  name: a2m
  hidden: 16
  latent: 4
  gcn_features: 4
train:
  steps: 6
  batch_size: 8
  lr: 1.0e-3
  log_every: 2
  ckpt_every: 3
  threads: 1
  out_dir: runs/tiny_a2m
