# Stage 5 of the shipped HumanAct12 model (stage 6 follows): 9,000 more
# steps from the stage-4 weights (humanact12_stage4.yaml) at lr 1e-4 (cosine to 0), KL 1e-3.
#   motiongen train --config configs/humanact12_stage5.yaml          (1 process x 1 thread, ~90 min)
# Run with train.init_from=humanact12 while the shipped weights were stage 4's (docs/training.md).
base: humanact12_stage4.yaml
train:
  steps: 9000
  seed: 4
  eval_every: 1500
  init_from: runs/humanact12_stage4
  out_dir: runs/humanact12_stage5
