# Stage 2 of the CMU generator (`--checkpoint cmu`): 2,500 more steps from stage 1's weights
# (cmu_stage1.yaml) with the HumanAct12 model's stage-2 recipe: the published lr 2e-4 (cosine to 0)
# and KL weight 1e-3.
#   motiongen train --config configs/cmu_stage2.yaml          (1 process x 1 thread, ~50 min here)
# Run with train.init_from=cmu while the shipped name held stage 1's weights. Replaces stage 1 only
# if its 20-replication row beats stage 1's in both FID and accuracy under the shipped CMU
# evaluator (rule written before the run).
base: cmu_stage1.yaml
model:
  kl_weight: 1.0e-3
train:
  steps: 2500
  lr: 2.0e-4
  warmup_steps: 100
  seed: 1
  eval_every: 0
  init_from: runs/cmu_stage1
  out_dir: runs/cmu_stage2
