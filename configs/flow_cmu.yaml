# motiongen's own generator on the CMU 8-action set (`--checkpoint flow_cmu`): MotionFlow
# (src/motiongen/models/flow.py) with the HumanAct12 recipe's network, on CMU's 100-frame windows
# (25 tokens of 4 frames) at the protocol's scale (0.05), the padding of shorter clips masked out.
# One command (run 4: 6,000 steps in 44.9 min here, 1 process x 2 threads):
#   motiongen train --config configs/flow_cmu.yaml
# Why each setting: docs/experiments.md (MotionFlow, runs 2 and 4).
data:
  path: ${MOTIONGEN_DATA}/cmu_a2m
  length: 100
  scale: 0.05
  pad_mask: true
model:
  name: flow
  patch: 4
  width: 192
  layers: 4
  heads: 4
  ffn: 2
  velocity_weight: 1.0
  accel_weight: 1.0  # run 4, as HumanAct12's run 3: no token seams
  overlap: true  # run 4: tokens share half their frames with each neighbour
  cond_drop: 0.1
  prefix_prob: 0.5
  max_prefix: 30
  shortcut: true
  shortcut_share: 0.25
  steps: 4
  guidance: 2.0  # sampling default, chosen by run 4's rule (docs/experiments.md): w = 2 beat 1 in FID and accuracy
  context: 20
train:
  batch_size: 128
  lr: 5.0e-4
  schedule: cosine
  warmup_steps: 200
  grad_clip: 1.0
  weight_decay: 0.0
  log_every: 100
  ckpt_every: 500
  eval_every: 2000  # one replication under the shipped CMU evaluator, a progress signal (eval.jsonl)
  eval_evaluator: cmu
  threads: 2
  steps: 6000
  seed: 0
  out_dir: runs/flow_cmu
