# The pose-guided video GAN on Weizmann with the reference's body parts moved by their bones
# (`model.limb_warp`): `configs/video_weizmann.yaml` with that one option (docs/video.md). Its
# frames are read by MediaPipe within 2 px of the target pose in 55% of the held-out frames,
# against 43% for the default `video_weizmann`, at about a tenth of the speed less (about 100
# frames/s against 111 in one run of bench/video_speed.py), which is why it is not the default:
#   motiongen video --checkpoint video_weizmann_limb ...
# One command (about 80 min on a 2-core CPU; needs `posenet_weizmann`):
#   motiongen train --config configs/video_weizmann_limb.yaml
data:
  path: ${MOTIONGEN_DATA}/weizmann
  format: video
  split: train
  mirror: true  # half the pairs mirrored left-right with their poses (docs/experiments.md, the video GAN's run 8)
model:
  name: posegan
  filters: 16
  blocks: 4
  stem_kernel: 3
  disc_filters: 32
  generator: warp
  limb_warp: true  # the reference's parts moved by their bones (Siarohin et al. 2018; docs/experiments.md, the video GAN's runs 16 and 18)
  critic: posenet_weizmann
  pixel_weight: 10.0
  gan_weight: 1.0
  pose_weight: 10.0
  identity_weight: 1.0
train:
  steps: 10000
  batch_size: 10
  lr: 1.0e-4
  schedule: linear  # constant for 5,000 steps, then linearly to 0 (Zhu et al. 2017; docs/experiments.md, the video GAN's run 10)
  betas: [0.5, 0.999]
  grad_clip: 0.0
  image_pool: 50
  log_every: 100
  ckpt_every: 500
  threads: 2
  out_dir: runs/video_weizmann_limb
