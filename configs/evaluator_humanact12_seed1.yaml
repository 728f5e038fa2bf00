# The protocol's evaluator trained with seed 1: one of the three HumanAct12 evaluators runs are
# chosen by (docs/results.md, MotionFlow), beside the shipped one (seed 0). Reproduces
# src/motiongen/pretrained/evaluator_humanact12_seed1 (12.5 min here, 1 thread):
#   motiongen train --config configs/evaluator_humanact12_seed1.yaml
base: evaluator_humanact12.yaml
train:
  seed: 1
  out_dir: runs/evaluator_humanact12_seed1
