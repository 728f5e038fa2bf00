# MotionFlow on HumanAct12 in ONE guidance-free step (`--checkpoint flow_humanact12_1step`, the
# default generator): the shipped `flow_humanact12` (4 steps, guidance 2: eight network passes per
# sample) distilled into a student started from its weights, which learns to land in one pass
# where the teacher's guided steps land from the same noise (docs/experiments.md, MotionFlow
# item 9); then the same distillation with half the known-prefix windows knowing the student's
# own last frames instead of the data's, as a long motion's later windows do (item 11); then those
# own frames taken from the tail of up to four windows chained as sampling chains them (item 12). One
# command, after the teacher exists (shipped, or trained by configs/flow_humanact12.yaml):
#   motiongen train --config configs/flow_humanact12_1step.yaml
# (Since 6dcb295 phases 2 and 3 make own-tail windows only for the windows that use them, which
# draws other random numbers than the shipped run did: a rerun is the same recipe, not the same bits.)
base: flow_humanact12.yaml
model:
  teacher: flow_humanact12
  teacher_steps: 4
  teacher_guidance: 2.0
  steps: 1  # sampling defaults: the one step it was distilled for, no guidance
  guidance: 1.0
train:
  init_from: flow_humanact12
  steps: 3000
  lr: 2.0e-4
  warmup_steps: 100
  eval_every: 1000
  out_dir: runs/flow_humanact12_1step
phases:
  - name: distill  # 38.9 min here (1 process x 2 threads)
  - name: tails  # 17.7 min (item 11: it started from phase 1's shipped float16 file)
    model: {own_tails: 0.5}
    train: {steps: 1500, lr: 1.0e-4, eval_every: 0}
  - name: chains  # 14.2 min; the shipped weights (item 12: it started from phase 2's shipped float16 file)
    # context 4: a sampling default (later windows know the last 4 frames), chosen after training by
    # docs/experiments.md MotionFlow items 16-17 (1,200-frame FID averaged 0.467 / 0.231 / 0.213 at 20 / 8 / 4)
    model: {own_tails: 0.5, own_tails_depth: 4, context: 4}
    train: {steps: 1000, lr: 1.0e-4, eval_every: 0}
