# Stage 18 of the HumanAct12 model, variant B: 4,000 steps from the stage-15 weights with stage 15's
# recipe (KL 1e-2, motion-flow weight 1.0) but the peak learning rate doubled, 2e-4 -> 4e-4 (100
# warm-up steps, cosine to 0); seed 17, side by side with variant A
# (humanact12_stage18_velocity0.5.yaml). Same rule (see that file), written before either ran.
#   motiongen train --config configs/humanact12_stage18_lr4e-4.yaml
# (Until the run had been evaluated this file extended variant A and set the motion-flow weight
# back to 1.0; it now extends stage 15 directly. The resolved config is the same.)
base: humanact12_stage15.yaml
train:
  steps: 4000
  seed: 17
  lr: 4.0e-4
  init_from: runs/humanact12_stage15
  out_dir: runs/humanact12_stage18_lr4e-4
