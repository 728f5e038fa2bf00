# Stage 1 of the shipped HumanAct12 model (`--checkpoint humanact12`; stages 2 and 3 are
# humanact12_stage2.yaml and humanact12_stage3.yaml): Action2Motion + initial pose generator +
# GCN decoder, the ablation's "both" row trained 10x longer. On a 2-core CPU:
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/humanact12_stage1.yaml
# (2 processes x 1 thread, global batch 128; one process trains the same recipe, ~15% slower).
# docs/training.md says how the shipped weights themselves were made (a run resumed once).
base: a2m_ipg_gcn_humanact12.yaml
train:
  steps: 20000
  ckpt_every: 500
  log_every: 100
  out_dir: runs/humanact12_stage1
