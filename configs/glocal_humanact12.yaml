# The shipped GlocalNet on HumanAct12 (`--checkpoint glocal_humanact12`; Battan et al. 2021):
# GloGen (key poses every 5 frames, a conditional VAE) trained alone on real keys, then LocGen
# (the frames between keys) alone on real keys, then both end to end. 81-frame windows that run
# on past a clip's end into clips of the same action (run 4), LocGen a conditional VAE with its
# own KL weight and a prior learned from the keys (runs 5-6), and last the initial-pose generator
# and GloGen's prior each retrained alone as learned mixtures (runs 7-9), and last GloGen retrained
# with a causal posterior (run 11, docs/experiments.md). One command:
#   motiongen train --config configs/glocal_humanact12.yaml
# Each phase's wall time here is in its comment (1 process x 2 threads).
data:
  path: ${MOTIONGEN_DATA}/humanact12
  length: 81
  scale: 1.0
  pad_mask: true
  chain_clips: true  # run 4: windows run on into same-action clips (docs/experiments.md)
  chain_blend: 8
model:
  name: glocal
  key_every: 5
  hidden: 128
  latent: 32
  local_hidden: 256
  local_latent: 16  # run 4: LocGen as a conditional VAE (under kl_weight its latent collapsed: KL 2e-8)
  local_kl_weight: 1.0e-4  # run 5: LocGen's own KL weight (its latent then carries 19 nats per segment)
  local_prior: true  # run 6: LocGen's prior learned from the keys (with N(0, I) samples overshot)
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
  out_dir: runs/glocal_humanact12
phases:
  - name: global  # 37.2 min here
    model: {stage: global}
    train: {steps: 14000, seed: 0}
  - name: local  # 3.7 min (run 6)
    model: {stage: local}
    train: {steps: 3000, seed: 1}
  - name: joint  # 15.4 min (run 6)
    model: {stage: joint}
    train: {steps: 5000, lr: 3.0e-4, seed: 2}
  - name: init  # 5.6 min (run 7)
    # the initial-pose generator retrained afresh and alone, with a learned mixture prior
    model: {stage: init, init_components: 10, initial_kl_weight: 1.0e-3}
    train: {steps: 20000, lr: 1.0e-3, seed: 3, reinit: [init_encoder, init_decoder, init_prior]}
  - name: prior  # 22.7 min (run 8)
    # GloGen's prior retrained afresh and alone as a mixture, fitted to its frozen posterior
    model: {stage: prior, prior_components: 10}
    train: {seed: 4, reinit: [prior]}
  - name: init2  # 6.0 min (run 9)
    # the initial-pose generator retrained afresh once more, at KL weight 1e-4. Phase 4's is
    # replaced; it stays because the shipped weights' recorded chain went through it (phase 5
    # neither reads nor trains it, so without phase 4 the weights would come out the same)
    model: {stage: init, initial_kl_weight: 1.0e-4}
    train: {seed: 3, reinit: [init_encoder, init_decoder, init_prior]}
  - name: global2  # 29.7 min (run 11); the shipped weights
    # GloGen (posterior, prior, decoder) retrained afresh with a causal posterior q(z_j | keys <= j)
    # and phase 5's mixture prior trained with it; the initial-pose generator held at phase 6's.
    # Phase 5's prior and phase 1's GloGen are replaced (their phases stay: the recorded chain)
    model: {stage: global, posterior: causal}
    train:
      steps: 12000
      seed: 6
      reinit: [post_embed, post_gru, post_out, prior, dec_embed, dec_gru, dec_out]
      freeze: [init_encoder, init_decoder, init_prior]
