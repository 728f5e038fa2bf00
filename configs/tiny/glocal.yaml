# Smoke-test sizes of GlocalNet: its three stages in one run each is what the recipes do.
data:
  path: ${MOTIONGEN_DATA}/humanact12
  length: 16
  pad_mask: true
model:
  name: glocal
  key_every: 3
  hidden: 16
  latent: 4
  local_hidden: 16
train:
  steps: 6
  batch_size: 8
  lr: 1.0e-3
  log_every: 2
  ckpt_every: 3
  threads: 1
  out_dir: runs/tiny_glocal
