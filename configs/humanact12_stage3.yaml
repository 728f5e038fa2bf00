# Stage 3 of the shipped HumanAct12 model (stage 4 follows): 4,000 more steps from the
# stage-2 weights (humanact12_stage2.yaml) at half stage 2's learning rate (1e-4, cosine to 0),
# same KL weight (1e-3).
#   motiongen train --config configs/humanact12_stage3.yaml          (1 process x 1 thread, ~40 min)
# The shipped weights were made with train.init_from=runs/ft_kl1e-3, stage 2's run folder then.
base: humanact12_stage2.yaml
train:
  steps: 4000
  lr: 1.0e-4
  seed: 2
  init_from: runs/humanact12_stage2
  out_dir: runs/humanact12_stage3
