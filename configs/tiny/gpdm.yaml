# Smoke-test sizes of the GPDM: a few points per class, two rounds of Algorithm 1.
data:
  path: ${MOTIONGEN_DATA}/humanact12
model:
  name: gpdm
  frame_step: 2
  max_frames: 12
  max_sequence_frames: 6
  iterations: 2
  lbfgs_steps: 5
train:
  threads: 1
  out_dir: runs/tiny_gpdm
