# The CMU evaluator, trained on: 4,000 more steps from the 2,000-step shipped weights
# (evaluator_cmu.yaml), whose accuracy on real clips was 0.905 (the published one's is about 0.94).
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/evaluator_cmu_stage2.yaml
# Run with train.init_from=evaluator_cmu while the shipped name held the 2,000-step weights.
# Replaces them only if the protocol's ground-truth row (real clips, 20 replications) classifies
# real clips more accurately (rule written before the run); every CMU row is then re-evaluated.
base: evaluator_cmu.yaml
train:
  steps: 4000
  lr: 5.0e-4
  seed: 1
  init_from: runs/evaluator_cmu
  out_dir: runs/evaluator_cmu_stage2
