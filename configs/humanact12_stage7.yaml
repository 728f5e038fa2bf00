# Stage 7 of the HumanAct12 model, control: 5,000 more steps from the stage-6 weights
# (humanact12_stage6.yaml, shipped until now) at lr 1e-4 (cosine to 0), KL 1e-3, the published loss.
#   motiongen train --config configs/humanact12_stage7.yaml          (1 process x 1 thread, ~50 min)
# Run side by side with humanact12_stage7_velocity.yaml. The rule, written before either ran:
# a stage-7 run replaces stage 6 only if its 20-replication row beats stage 6's in both FID and
# accuracy; if both runs do, the velocity run is shipped only if it also beats this control in
# both, otherwise this one is.
base: humanact12_stage6.yaml
train:
  steps: 5000
  seed: 6
  eval_every: 0
  init_from: runs/humanact12_stage6
  out_dir: runs/humanact12_stage7
