# Stage 4 of the CMU generator (`--checkpoint cmu`): 2,500 more steps from stage 3's weights with
# stage 3's recipe (motion-flow weight 1, lr 5e-4 after 100 warm-up steps, cosine to 0, KL 1e-4),
# seed 3, 1 process x 2 threads:
#   motiongen train --config configs/cmu_stage4.yaml train.threads=2
# On a fresh checkout, make runs/cmu_stage3/checkpoint/ from stage 3's shipped weights first
# (config.json and model.safetensors of src/motiongen/pretrained/cmu/, or of commit 9e516d3 once
# a later stage replaces them).
# Rule, written before the run: it replaces stage 3 only if, against stage 3's row under the
# shipped CMU evaluator over the same 20 replications (bench/results/quality_cmu_stage3.json, no
# MMD), its paired accuracy difference is positive with the 95% interval above 0 and its paired
# FID difference is not significantly positive (mean minus half-width <= 0), both as printed by
# `motiongen compare`.
base: cmu_stage3.yaml
train:
  steps: 2500
  seed: 3
  init_from: runs/cmu_stage3
  out_dir: runs/cmu_stage4
