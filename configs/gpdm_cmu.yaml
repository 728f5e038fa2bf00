# The shipped GPDM on CMU (`--checkpoint gpdm_cmu`; Wang, Fleet & Hertzmann 2008):
# one model per class, 3-D latents, a pose point every frame (12 Hz), 400 points per class
# from at most 60 points (5 s) of each clip, Algorithm 1 with L-BFGS. One command:
#   motiongen train --config configs/gpdm_cmu.yaml
# Fitting takes 2.3 minutes here (1 process x 2 threads).
data:
  path: ${MOTIONGEN_DATA}/cmu_a2m
  scale: 0.05  # PROTOCOL §1: the evaluator's units
model:
  name: gpdm
  latent_dim: 3
  frame_step: 1
  max_frames: 400
  max_sequence_frames: 60
  iterations: 10
  lbfgs_steps: 25
train:
  threads: 2
  out_dir: runs/gpdm_cmu
