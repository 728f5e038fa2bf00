# The shipped CMU generator (`--checkpoint cmu`): the HumanAct12 model's recipe (Action2Motion +
# initial pose generator + GCN decoder, lr 1e-3 with cosine decay, KL weight 1e-4) on the CMU
# 8-action set, 100-frame windows, positions / 20 (PROTOCOL §1).
#   motiongen train --config configs/cmu_stage1.yaml          (1 process x 1 thread, ~120 min here beside other runs)
base: a2m_cmu.yaml
model:
  initial_pose_generator: true
  decoder: gcn
train:
  steps: 6000
  ckpt_every: 500
  eval_every: 1000
  eval_evaluator: cmu
  threads: 1
  out_dir: runs/cmu_stage1
