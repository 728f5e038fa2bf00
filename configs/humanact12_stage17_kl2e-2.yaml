# Stage 17 of the HumanAct12 model, variant A: 6,000 steps from the stage-15 weights with stage 15's
# recipe (lr 2e-4 after 100 warm-up steps, cosine to 0, motion-flow weight 1.0) but the KL weight
# doubled, 1e-2 -> 2e-2; seed 16, 1 process x 1 thread, side by side with variant B
# (humanact12_stage17_kl1.5e-2.yaml, KL 1.5e-2):
#   motiongen train --config configs/humanact12_stage17_kl2e-2.yaml
# Why: stage 16 showed that 5,000 more steps of stage 15's recipe no longer buy a gain the protocol
# can see, and every KL rise so far (1e-4 -> 1e-3 -> 3e-3 -> 1e-2) bought the largest steps in
# accuracy; tripling it (3e-2, stage 10) cost too much reconstruction, so these two try smaller rises.
# Rule, written before either ran (the paired test of stages 13 to 16): a run replaces stage 15 only
# if, against stage 15's row over the same 20 replications, its paired accuracy difference is
# positive with the 95% interval above 0 and its paired FID difference is not significantly
# positive (mean minus half-width <= 0), both as printed by `motiongen compare`. If both runs meet
# it, the one with the higher mean accuracy ships.
# On a fresh checkout, runs/humanact12_stage15/checkpoint/ is a copy of the shipped weights
# (src/motiongen/pretrained/humanact12/{config.json,model.safetensors}, which are stage 15's).
base: humanact12_stage15.yaml
model:
  kl_weight: 2.0e-2
train:
  steps: 6000
  seed: 16
  init_from: runs/humanact12_stage15
  out_dir: runs/humanact12_stage17_kl2e-2
