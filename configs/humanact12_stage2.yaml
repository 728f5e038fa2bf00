# Stage 2 of the shipped HumanAct12 model (`--checkpoint humanact12`; stage 3 follows): 6,000
# more steps from the stage-1 weights (configs/humanact12_stage1.yaml, 20,000 steps) at the
# published learning rate (2e-4, cosine to 0) and the KL weight of Action2Motion's released
# Lie-algebra model (1e-3).
#   motiongen train --config configs/humanact12_stage2.yaml          (1 process x 1 thread, ~60 min)
# init_from names stage 1's run folder; the shipped weights were made with
# train.init_from=humanact12, which then held exactly stage 1's weights (docs/training.md).
base: humanact12_stage1.yaml
model:
  kl_weight: 1.0e-3
train:
  steps: 6000
  lr: 2.0e-4
  warmup_steps: 100
  seed: 1
  eval_every: 1000
  eval_evaluator: humanact12
  init_from: runs/humanact12_stage1
  out_dir: runs/humanact12_stage2
