# Stage 10 of the HumanAct12 model: 5,000 more steps from the stage-9 weights with stage 8's recipe
# (lr 1e-4 cosine to 0, motion-flow weight 1.0) and the KL weight raised again, 3e-3 -> 1e-2.
# Why: every rise of the KL weight so far (1e-4 -> 1e-3 -> 3e-3) raised accuracy, and stage 9's
# samples are twice as spread within a class as real clips (multimodality 2.15 against 1.13);
# a stronger prior term pulls the posterior the decoder is trained on toward the prior it samples from.
#   motiongen train --config configs/humanact12_stage10.yaml     (1 process x 1 thread, ~50 min)
# Run side by side with humanact12_stage10_kl3e-2.yaml. Rule, written before either ran: a run
# replaces stage 9 only if its 20-replication row beats stage 9's in both FID and accuracy; if both
# runs do, the one with the higher accuracy is shipped.
base: humanact12_stage8.yaml
model:
  kl_weight: 1.0e-2
train:
  steps: 5000
  seed: 9
  init_from: runs/humanact12_stage9
  out_dir: runs/humanact12_stage10
