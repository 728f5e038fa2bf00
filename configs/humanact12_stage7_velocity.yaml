# Stage 7, variant: as humanact12_stage7.yaml, plus a motion-flow term (GlocalNet's velocity loss,
# weight 1.0): the squared error of frame-to-frame differences. Aimed at what stage 6 gets wrong:
# arm actions move too little and slow actions too jittery (docs/results.md, per-class accuracy).
base: humanact12_stage7.yaml
model:
  velocity_weight: 1.0
train:
  out_dir: runs/humanact12_stage7_velocity
