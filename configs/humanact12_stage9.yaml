# Stage 9 of the HumanAct12 model: 4,000 more steps from the stage-8 weights with stage 8's recipe
# (lr 1e-4 cosine to 0, KL 3e-3, motion-flow weight 1.0), seed 8, 2 processes under torchrun.
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/humanact12_stage9.yaml
# Replaces stage 8 only if its 20-replication row beats stage 8's in both FID and accuracy
# (rule written before the run).
base: humanact12_stage8.yaml
train:
  steps: 4000
  seed: 8
  init_from: runs/humanact12_stage8
  out_dir: runs/humanact12_stage9
