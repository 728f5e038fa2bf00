# Stage 8 of the HumanAct12 model: 5,000 more steps from the stage-7 weights (humanact12_stage7.yaml)
# at lr 1e-4 (cosine to 0), with the KL weight 3e-3 (stage 3's alternative: better FID and
# accuracy, but less smooth) and the motion-flow term of weight 1.0 (stage 7's variant: jitter at
# real's level, FID worse), to see whether the two together keep the gains of both.
#   motiongen train --config configs/humanact12_stage8.yaml          (1 process x 1 thread, ~50 min)
# Run with train.init_from=humanact12 while the shipped weights were stage 7's. Replaces stage 7
# only if its 20-replication row beats stage 7's in both FID and accuracy (rule written before the run).
base: humanact12_stage7.yaml
model:
  kl_weight: 3.0e-3
  velocity_weight: 1.0
train:
  steps: 5000
  seed: 7
  eval_every: 0
  init_from: runs/humanact12_stage7
  out_dir: runs/humanact12_stage8
