# Stage 18 of the HumanAct12 model, variant B: as humanact12_stage18_velocity0.5.yaml (4,000 steps
# from the stage-15 weights, seed 17) but with stage 15's motion-flow weight 1.0 and the peak
# learning rate doubled, 2e-4 -> 4e-4 (100 warm-up steps, cosine to 0). Same rule (see that file),
# written before either ran.
#   motiongen train --config configs/humanact12_stage18_lr4e-4.yaml
base: humanact12_stage18_velocity0.5.yaml
model:
  velocity_weight: 1.0
train:
  lr: 4.0e-4
  out_dir: runs/humanact12_stage18_lr4e-4
