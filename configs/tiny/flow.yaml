# Smoke-test sizes of MotionFlow (tests/test_flow.py).
data:
  path: ${MOTIONGEN_DATA}/humanact12
  length: 16
  pad_mask: true
model:
  name: flow
  width: 32
  layers: 1
  heads: 2
  max_prefix: 6
  context: 4
  shortcut: true
train:
  steps: 6
  batch_size: 8
  lr: 1.0e-3
  log_every: 2
  ckpt_every: 3
  threads: 1
  out_dir: runs/tiny_flow
