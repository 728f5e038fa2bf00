# The shipped GPDM on HumanAct12 (`--checkpoint gpdm_humanact12`; Wang, Fleet & Hertzmann 2008):
# one model per class, 3-D latents, a pose point every 2 frames (10 Hz), 400 points per class
# from at most 60 points (6 s) of each clip, Algorithm 1 with L-BFGS. One command:
#   motiongen train --config configs/gpdm_humanact12.yaml
# Fitting takes 5.3 minutes here (1 process x 2 threads).
data:
  path: ${MOTIONGEN_DATA}/humanact12
model:
  name: gpdm
  latent_dim: 3
  frame_step: 2
  max_frames: 400
  max_sequence_frames: 60
  iterations: 10
  lbfgs_steps: 25
  balanced: true  # the dynamics term weighted by D/d: the plain MAP switched the RBF dynamics off (docs/experiments.md)
  noise_scale: 0.5  # sampling default, chosen by GPDM item 9's rule under the seed-1 and seed-2 evaluators (docs/experiments.md)
train:
  threads: 2
  out_dir: runs/gpdm_humanact12
