# Stage 15 of the HumanAct12 model: 10,000 more steps from the stage-14 weights with stage 14's
# recipe (lr 2e-4 after 100 warm-up steps, cosine to 0, KL 1e-2, motion-flow weight 1.0), seed 14,
# 2 processes under torchrun:
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/humanact12_stage15.yaml
# The longest stage since stage 1 (16,000 steps at first; cut to 10,000 after 700 steps, before any
# evaluation, when the machine gave 1.7 steps/s, so that it finishes inside the session). At
# ~0.0005 accuracy per 1,000 steps, 5,000-step stages close the gap to the published 0.917 slowly.
# On a fresh checkout, make runs/humanact12_stage14/checkpoint/ from stage 14's shipped weights,
# which were replaced by stage 15's: for f in config.json model.safetensors; do git show
# 2e6324b:src/motiongen/pretrained/humanact12/$f > runs/humanact12_stage14/checkpoint/$f; done
# Rule, written before the run (the paired test of stages 13 and 14): it replaces stage 14 only if,
# against stage 14's row over the same 20 replications, its paired accuracy difference is positive
# with the 95% interval above 0 and its paired FID difference is not significantly positive
# (mean minus half-width <= 0), both as printed by `motiongen compare`.
base: humanact12_stage14.yaml
train:
  steps: 10000
  seed: 14
  init_from: runs/humanact12_stage14
  out_dir: runs/humanact12_stage15
