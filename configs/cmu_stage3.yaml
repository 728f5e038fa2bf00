# Stage 3 of the CMU generator (`--checkpoint cmu`): 3,500 more steps from stage 1's weights
# (cmu_stage1.yaml; stage 2 was not shipped) with GlocalNet's motion-flow term (weight 1), which
# on HumanAct12 paid back the smoothness every other change cost, at lr 5e-4 (100 warm-up steps,
# cosine to 0) and stage 1's KL weight 1e-4, seed 2.
#   motiongen train --config configs/cmu_stage3.yaml          (1 process x 1 thread)
# On a fresh checkout, make runs/cmu_stage1/checkpoint/ from stage 1's weights first. They were
# the shipped `cmu` until this stage replaced them (comment updated after the run; commit d475250
# still has them):
#   mkdir -p runs/cmu_stage1/checkpoint && for f in config.json model.safetensors; do
#   git show d475250:src/motiongen/pretrained/cmu/$f > runs/cmu_stage1/checkpoint/$f; done
# Rule, written before the run (HumanAct12's paired test): it replaces stage 1 only if, against
# stage 1's row under the shipped CMU evaluator over the same 20 replications (no MMD;
# bench/results/quality_cmu_stage1_evaluator_stage2.json re-run with `--evaluator cmu`, so that
# both files name the same evaluator), its paired accuracy
# difference is positive with the 95% interval above 0 and its paired FID difference is not
# significantly positive (mean minus half-width <= 0), both as printed by `motiongen compare`.
base: cmu_stage1.yaml
model:
  velocity_weight: 1.0
train:
  steps: 3500
  lr: 5.0e-4
  warmup_steps: 100
  seed: 2
  eval_every: 0
  init_from: runs/cmu_stage1
  out_dir: runs/cmu_stage3
