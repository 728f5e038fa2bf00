# Stage 12 of the HumanAct12 model: 4,000 more steps from the stage-11 weights with stage 11's
# recipe but twice the peak learning rate (2e-4, the published rate, 100 warm-up steps, cosine to
# 0): every stage since stage 3 restarted at 1e-4, and the gain per 1,000 steps at one recipe keeps
# falling (stage 11: 0.0008 accuracy). Seed 11, 2 processes under torchrun:
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/humanact12_stage12.yaml
# Rule, written before the run: it replaces stage 11 only if its 20-replication row beats stage 11's
# in both FID and accuracy.
base: humanact12_stage11.yaml
train:
  steps: 4000
  lr: 2.0e-4
  warmup_steps: 100
  seed: 11
  init_from: runs/humanact12_stage11
  out_dir: runs/humanact12_stage12
