# Stage 13, variant: as humanact12_stage13.yaml but with twice the batch (256 clips per step) for
# half the steps (4,000), so both runs see the same number of clips; the peak learning rate is
# scaled by sqrt(2) (2e-4 -> 2.8e-4), the usual rule for Adam. Tests whether gradient noise at
# batch 128 is what limits the late stages. Same rule as humanact12_stage13.yaml.
#   motiongen train --config configs/humanact12_stage13_batch256.yaml     (1 process x 1 thread)
base: humanact12_stage13.yaml
train:
  steps: 4000
  batch_size: 256
  lr: 2.8e-4
  out_dir: runs/humanact12_stage13_batch256
