# Stage 4 of the shipped HumanAct12 model (stage 5 follows): 8,000 more
# steps from the stage-3 weights (humanact12_stage3.yaml) at lr 1e-4 (cosine to 0), KL 1e-3.
#   motiongen train --config configs/humanact12_stage4.yaml          (1 process x 1 thread, ~80 min)
# The shipped weights were made with train.init_from=humanact12, which then held stage 3's weights.
base: humanact12_stage3.yaml
train:
  steps: 8000
  seed: 3
  init_from: runs/humanact12_stage3
  out_dir: runs/humanact12_stage4
