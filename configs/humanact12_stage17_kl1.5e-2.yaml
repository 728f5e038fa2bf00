# Stage 17 of the HumanAct12 model, variant B: as humanact12_stage17_kl2e-2.yaml (6,000 steps from
# the stage-15 weights, seed 16) with the KL weight 1.5e-2 instead of 2e-2. Same rule (see that
# file), written before either ran.
#   motiongen train --config configs/humanact12_stage17_kl1.5e-2.yaml
base: humanact12_stage17_kl2e-2.yaml
model:
  kl_weight: 1.5e-2
train:
  out_dir: runs/humanact12_stage17_kl1.5e-2
