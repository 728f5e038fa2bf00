# Stage 11 of the HumanAct12 model: 5,000 more steps from the stage-10 weights with stage 10's
# recipe (lr 1e-4 cosine to 0, KL 1e-2, motion-flow weight 1.0), seed 10.
#   motiongen train --config configs/humanact12_stage11.yaml     (1 process x 1 thread, ~50 min)
# Run side by side with humanact12_stage11_velocity2.yaml. Rule, written before either ran: a run
# replaces stage 10 only if its 20-replication row beats stage 10's in both FID and accuracy; if
# both runs do, the one with the higher accuracy is shipped.
base: humanact12_stage10.yaml
train:
  steps: 5000
  seed: 10
  init_from: runs/humanact12_stage10
  out_dir: runs/humanact12_stage11
