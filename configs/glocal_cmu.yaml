# The shipped GlocalNet on the CMU 8-action set (`--checkpoint glocal_cmu`; Battan et al. 2021):
# GloGen (key poses every 4 frames at 12 Hz, a conditional VAE) trained alone on real keys, then LocGen
# (the frames between keys) alone on real keys, then both end to end. 101-frame windows, positions / 20 (PROTOCOL §1), that
# run on past a clip's end into clips of the same action (run 4), and last the initial-pose generator
# retrained alone with a learned mixture prior (run 7, docs/experiments.md). One command:
#   motiongen train --config configs/glocal_cmu.yaml
# Each phase's wall time here is in its comment (1 process x 2 threads). Fewer steps than
# HumanAct12's: the session's time, not a choice made on any evaluation.
data:
  path: ${MOTIONGEN_DATA}/cmu_a2m
  length: 101
  scale: 0.05
  pad_mask: true
  chain_clips: true  # run 4: windows run on into same-action clips (docs/experiments.md)
  chain_blend: 5
model:
  name: glocal
  key_every: 4
  hidden: 128
  latent: 32
  local_hidden: 256
  local_latent: 16  # run 4: LocGen as a conditional VAE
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
  - name: global  # 19.3 min here
    model: {stage: global}
    train: {steps: 6000, seed: 0}
  - name: local  # 2.3 min
    model: {stage: local}
    train: {steps: 1500, seed: 1}
  - name: joint  # 10.6 min
    model: {stage: joint}
    train: {steps: 2500, lr: 3.0e-4, seed: 2}
  - name: init  # 5.9 min (run 7); the shipped weights
    # the initial-pose generator retrained afresh and alone, with a learned mixture prior
    model: {stage: init, init_components: 10, initial_kl_weight: 1.0e-3}
    train: {steps: 20000, lr: 1.0e-3, seed: 3, reinit: [init_encoder, init_decoder, init_prior]}
