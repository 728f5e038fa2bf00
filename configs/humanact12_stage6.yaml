# Stage 6, the last, of the shipped HumanAct12 model (`--checkpoint humanact12`): 5,000 more
# steps from the stage-5 weights (humanact12_stage5.yaml) at lr 1e-4 (cosine to 0), KL 1e-3.
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/humanact12_stage6.yaml
# (2 processes x 1 thread, ~30 min). Run with train.init_from=humanact12 while the shipped
# weights were stage 5's. Replaces stage 5 only if its 20-replication row beats stage 5's in both
# FID and accuracy (rule written before the run).
base: humanact12_stage5.yaml
train:
  steps: 5000
  seed: 5
  eval_every: 0
  init_from: runs/humanact12_stage5
  out_dir: runs/humanact12_stage6
