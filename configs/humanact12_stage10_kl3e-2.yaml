# Stage 10, variant: as humanact12_stage10.yaml with the KL weight 3e-2 instead of 1e-2.
# Same rule (see humanact12_stage10.yaml), written before either ran.
base: humanact12_stage10.yaml
model:
  kl_weight: 3.0e-2
train:
  out_dir: runs/humanact12_stage10_kl3e-2
