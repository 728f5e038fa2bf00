# Stage 14 of the HumanAct12 model: 5,000 more steps from the stage-13 weights with stage 13's
# recipe (lr 2e-4 after 100 warm-up steps, cosine to 0, KL 1e-2, motion-flow weight 1.0), seed 13,
# 2 processes under torchrun:
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/humanact12_stage14.yaml
# Rule, written before the run (stage 13's paired test): it replaces stage 13 only if, against
# stage 13's row over the same 20 replications, its paired accuracy difference is positive with
# the 95% interval above 0 and its paired FID difference is not significantly positive
# (mean minus half-width <= 0), both as printed by `motiongen compare`.
base: humanact12_stage13.yaml
train:
  steps: 5000
  seed: 13
  init_from: runs/humanact12_stage13
  out_dir: runs/humanact12_stage14
