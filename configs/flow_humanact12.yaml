# motiongen's own generator on HumanAct12 (`--checkpoint flow_humanact12`): MotionFlow, a
# few-step flow-matching transformer over 4-frame tokens (src/motiongen/models/flow.py), trained
# on 60-frame windows with the padding of shorter clips masked out. One command:
#   motiongen train --config configs/flow_humanact12.yaml
# Wall time here in the run's comment (1 process x 2 threads). Why each setting: docs/experiments.md.
data:
  path: ${MOTIONGEN_DATA}/humanact12
  length: 60
  scale: 1.0
  pad_mask: true
model:
  name: flow
  patch: 4
  width: 192
  layers: 4
  heads: 4
  ffn: 2
  velocity_weight: 1.0
  accel_weight: 1.0  # run 3: the seams' jump is in the second difference
  overlap: true  # run 3: tokens share half their frames with each neighbour (no seams)
  cond_drop: 0.1
  prefix_prob: 0.5
  max_prefix: 30
  shortcut: true
  shortcut_share: 0.25
  steps: 4  # sampling default, chosen by run 1's rule (docs/experiments.md): 4 beat 2 and 1 under all three evaluators
  guidance: 2.0  # sampling default, chosen by run 3's rule (docs/experiments.md): w = 2 beat 1 under all three evaluators
  root_guidance: 1.0  # sampling default (MotionFlow item 19): the root's path unguided, the pose about it guided by 2
  context: 4  # sampling default (MotionFlow item 31): later windows know the last 4 frames (20 before; the student's since item 17)
train:
  batch_size: 128
  lr: 5.0e-4
  schedule: cosine
  warmup_steps: 200
  grad_clip: 1.0
  weight_decay: 0.0
  log_every: 100
  ckpt_every: 1000
  eval_every: 3000  # one replication under the shipped evaluator, a progress signal (eval.jsonl)
  eval_evaluator: humanact12
  threads: 2
  steps: 12000
  seed: 0
  out_dir: runs/flow_humanact12
