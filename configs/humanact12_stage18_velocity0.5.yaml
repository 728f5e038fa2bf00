# Stage 18 of the HumanAct12 model, variant A: 4,000 steps from the stage-15 weights with stage 15's
# recipe (lr 2e-4 after 100 warm-up steps, cosine to 0, KL 1e-2) but the motion-flow weight halved,
# 1.0 -> 0.5; seed 17, 1 process x 1 thread, side by side with variant B
# (humanact12_stage18_lr4e-4.yaml, peak lr 4e-4):
#   motiongen train --config configs/humanact12_stage18_velocity0.5.yaml
# Why: stage 17 showed the KL weight is past its best (1.5e-2: no change, 2e-2: worse), and stage
# 16 that more of stage 15's recipe buys nothing the protocol can see. Stage 15's samples are
# smoother than real motion (jitter 122 against 155 m/s^3), and motion-flow weight 2 (stage 11)
# made them smoother at a cost in FID; B tries the one lever whose last raise (stage 12, 1e-4 ->
# 2e-4) bought a step.
# Rule, written before either ran (the paired test of stages 13 to 17): a run replaces stage 15 only
# if, against stage 15's row over the same 20 replications, its paired accuracy difference is
# positive with the 95% interval above 0 and its paired FID difference is not significantly
# positive (mean minus half-width <= 0), both as printed by `motiongen compare`. If both runs meet
# it, the one with the higher mean accuracy ships.
# On a fresh checkout, runs/humanact12_stage15/checkpoint/ is a copy of the shipped weights
# (src/motiongen/pretrained/humanact12/{config.json,model.safetensors}, which are stage 15's).
base: humanact12_stage15.yaml
model:
  velocity_weight: 0.5
train:
  steps: 4000
  seed: 17
  init_from: runs/humanact12_stage15
  out_dir: runs/humanact12_stage18_velocity0.5
