# The protocol's evaluator on the CMU 8-action set: 100-frame windows, positions / 20.
base: evaluator_humanact12.yaml
data:
  path: ${MOTIONGEN_DATA}/cmu_a2m
  length: 100
  scale: 0.05
train:
  steps: 2000
  out_dir: runs/evaluator_cmu
