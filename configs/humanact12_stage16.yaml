# Stage 16 of the HumanAct12 model: 5,000 more steps from the stage-15 weights with stage 15's
# recipe (lr 2e-4 after 100 warm-up steps, cosine to 0, KL 1e-2, motion-flow weight 1.0), seed 15,
# 2 processes under torchrun:
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/humanact12_stage16.yaml
# Rule, written before the run (the paired test of stages 13 to 15): it replaces stage 15 only if,
# against stage 15's row over the same 20 replications, its paired accuracy difference is positive
# with the 95% interval above 0 and its paired FID difference is not significantly positive
# (mean minus half-width <= 0), both as printed by `motiongen compare`.
# On a fresh checkout, runs/humanact12_stage15/checkpoint/ is a copy of the shipped weights
# (src/motiongen/pretrained/humanact12/{config.json,model.safetensors}, which are stage 15's).
base: humanact12_stage15.yaml
train:
  steps: 5000
  seed: 15
  init_from: runs/humanact12_stage15
  out_dir: runs/humanact12_stage16
