# Stage 13 of the HumanAct12 model: 8,000 more steps from the stage-12 weights with stage 12's
# recipe (lr 2e-4 after 100 warm-up steps, cosine to 0, KL 1e-2, motion-flow weight 1.0), seed 12.
#   motiongen train --config configs/humanact12_stage13.yaml     (1 process x 1 thread, ~85 min)
# Run side by side with humanact12_stage13_batch256.yaml, which sees the same number of clips.
# Rule, written before either ran (a paired test, replacing "better in both means", which in
# stages 11 and 12 was decided inside the noise): a run replaces stage 12 only if, against stage
# 12's row over the same 20 replications (shared real windows and sampling seeds),
#   - its paired accuracy difference is positive with the 95% interval above 0, and
#   - its paired FID difference is not significantly positive (mean minus half-width <= 0).
# If both runs qualify, the one with the higher accuracy is shipped.
base: humanact12_stage12.yaml
train:
  steps: 8000
  seed: 12
  init_from: runs/humanact12_stage12
  out_dir: runs/humanact12_stage13
