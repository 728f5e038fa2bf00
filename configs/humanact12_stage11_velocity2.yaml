# Stage 11, variant: as humanact12_stage11.yaml with the motion-flow weight 2.0 instead of 1.0
# (never tuned so far; KL 1e-2 raised jitter 165 -> 171 m/s³ and bone-length std 0.64 -> 0.69 cm).
# Same rule (see humanact12_stage11.yaml), written before either ran.
base: humanact12_stage11.yaml
model:
  velocity_weight: 2.0
train:
  out_dir: runs/humanact12_stage11_velocity2
