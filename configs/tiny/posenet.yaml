# Smoke-test sizes of the cross-space critic (pose network F + identity classifier C).
data:
  path: ${MOTIONGEN_DATA}/weizmann
  format: video
model:
  name: posenet
  filters: 4
  depth: 2
train:
  steps: 4
  batch_size: 4
  lr: 1.0e-3
  log_every: 2
  ckpt_every: 2
  threads: 1
  out_dir: runs/tiny_posenet
