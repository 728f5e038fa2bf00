# Action2Motion's Lie-algebra variant with the extension's options: the shipped model's stage-1
# recipe (initial pose generator + GCN decoder, lr 1e-3 with cosine decay), but poses are the root
# position + per-joint axis-angle rotations (root trajectory weight 0.8) and the KL weight is the
# one Action2Motion published for this variant (1e-3). Generation decodes through FK with the
# skeleton's median bone lengths, so bones are rigid. An exploratory run, not the shipped model.
#   motiongen train --config configs/humanact12_lie.yaml          (1 process x 1 thread, ~55 min)
base: humanact12_stage1.yaml
model:
  representation: lie
  kl_weight: 1.0e-3
train:
  steps: 4000
  eval_every: 1000
  eval_evaluator: humanact12
  out_dir: runs/humanact12_lie
