# The shipped 2D GPDM on Weizmann's real video (`--checkpoint gpdm_weizmann`): one GPDM per action
# over the 2D poses MediaPipe reads off the frames (skeleton mediapipe15, pixels; scaled by 0.04 so
# a body is about as many units tall as a HumanAct12 body is metres), fitted on the training
# persons only (data.split=train: the persons' split of data/video.py holds p02, p04, p06 out).
# A pose point every 2 frames (12.5 Hz), 3-D latents, Algorithm 1 with L-BFGS, and the balanced
# GPDM (the dynamics term weighted by D/d: chosen over the plain MAP, which switched the RBF part of
# the dynamics off, and over fixed dynamics hyperparameters; docs/experiments.md), fitted to the
# root's track low-passed by a Gaussian of std 2 frames; a given pose starts the path at the
# latent of the nearest training pose. One command:
#   motiongen train --config configs/gpdm_weizmann.yaml
# The poses are read once (about 70 s here, then cached); fitting takes about a minute.
data:
  path: ${MOTIONGEN_DATA}/weizmann
  format: video_poses
  split: train
  scale: 0.04
model:
  name: gpdm
  latent_dim: 3
  frame_step: 2
  max_frames: 400
  max_sequence_frames: 60
  iterations: 10
  lbfgs_steps: 25
  balanced: true
  start_blend: 10  # a held-out person's first pose continues without a jump (their body is not a training body)
  start_latent: nearest  # a given pose starts at the latent of the nearest training pose (docs/experiments.md, 2D GPDM items 8 and 11)
  root_smooth: 2.0  # the root's track low-passed (std 2 frames) before the fit: MediaPipe's pelvis jitter is not motion (docs/experiments.md, 2D GPDM item 10)
train:
  threads: 2
  out_dir: runs/gpdm_weizmann
