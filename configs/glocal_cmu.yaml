# The shipped GlocalNet on the CMU 8-action set (`--checkpoint glocal_cmu`; Battan et al. 2021):
# GloGen (key poses every 4 frames at 12 Hz, a conditional VAE) trained alone on real keys, then LocGen
# (the frames between keys) alone on real keys, then both end to end. 101-frame windows, positions / 20 (PROTOCOL §1), padding
# past a clip's end masked out of the loss. One command:
#   motiongen train --config configs/glocal_cmu.yaml
# Each phase's wall time here is in its comment (1 process x 2 threads). Fewer steps than
# HumanAct12's: the session's time, not a choice made on any evaluation.
data:
  path: ${MOTIONGEN_DATA}/cmu_a2m
  length: 101
  scale: 0.05
  pad_mask: true
model:
  name: glocal
  key_every: 4
  hidden: 128
  latent: 32
  local_hidden: 256
  kl_weight: 1.0e-2  # run 2 (docs/experiments.md); run 1 had 1e-3
  initial_kl_weight: 1.0e-2
  own_prediction_ratio: 0.5
train:
  batch_size: 128
  lr: 1.0e-3
  schedule: cosine
  warmup_steps: 100
  grad_clip: 1.0
  log_every: 50
  ckpt_every: 500
  threads: 2
  out_dir: runs/glocal_cmu
phases:
  - name: global  # 5.9 min here
    model: {stage: global}
    train: {steps: 2000, seed: 0}
  - name: local  # 0.8 min
    model: {stage: local}
    train: {steps: 1000, seed: 1}
  - name: joint  # 4.5 min; the shipped weights
    model: {stage: joint}
    train: {steps: 1200, lr: 3.0e-4, seed: 2}
