# Action2Motion on HumanAct12 with the published position-based model defaults (Guo et al. 2020):
# hidden 128, latent 30, 60 frames, batch 128, KL weight 1e-4, own-prediction ratio 0.6.
# The training budget is ours (a 2-core CPU): 2000 steps at lr 1e-3 with cosine decay, where the
# published trainer runs far longer at lr 2e-4.
data:
  path: ${MOTIONGEN_DATA}/humanact12
  length: 60
  scale: 1.0
model:
  name: a2m
  hidden: 128
  latent: 30
  kl_weight: 1.0e-4
  own_prediction_ratio: 0.6
  initial_pose_generator: false
  decoder: fc
train:
  steps: 2000
  batch_size: 128
  lr: 1.0e-3
  schedule: cosine
  warmup_steps: 100
  grad_clip: 1.0
  log_every: 50
  ckpt_every: 250
  threads: 1
  out_dir: runs/a2m_humanact12
