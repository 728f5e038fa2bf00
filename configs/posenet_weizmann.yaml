# The cross-space constraints' critic on Weizmann (`models/posenet.py`): a pose network F trained
# on the training persons' real frames and their MediaPipe poses, with an identity classifier C
# over the training persons on the same trunk. The GAN's `model.critic` points at its checkpoint
# (frozen there). One command:
#   motiongen train --config configs/posenet_weizmann.yaml
data:
  path: ${MOTIONGEN_DATA}/weizmann
  format: video
  split: train
model:
  name: posenet
  filters: 32
  depth: 3
train:
  steps: 3000
  batch_size: 32
  lr: 1.0e-3
  schedule: cosine
  warmup_steps: 100
  grad_clip: 1.0
  log_every: 100
  ckpt_every: 500
  threads: 2
  out_dir: runs/posenet_weizmann
