# The shipped HumanAct12 model (`--checkpoint humanact12`): Action2Motion + initial pose generator
# + GCN decoder, the ablation's "both" row trained 8x longer. Made on this 2-core CPU with
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/humanact12_shipped.yaml
# (2 processes x 1 thread, global batch 128; one process gives the same model up to float order).
base: a2m_ipg_gcn_humanact12.yaml
train:
  steps: 16000
  ckpt_every: 500
  log_every: 100
  out_dir: runs/humanact12_shipped
