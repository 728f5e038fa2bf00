# Stage 5, variant: as humanact12_stage5.yaml, but the decoder is always fed its own previous
# prediction in training (own_prediction_ratio 1.0 instead of the published 0.6), as it is in
# generation. Tests whether the train/generate mismatch (exposure bias) limits class fidelity.
base: humanact12_stage5.yaml
model:
  own_prediction_ratio: 1.0
train:
  out_dir: runs/humanact12_stage5_own
