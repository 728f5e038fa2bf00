# The pose-guided video GAN on Weizmann with the reference's body parts moved by their bones
# (`model.limb_warp`; Siarohin et al. 2018; docs/experiments.md, the video GAN's runs 16 and 18):
# `configs/video_weizmann.yaml` with that one option. Its frames are read by MediaPipe within 2 px
# of the target pose in 55% of the held-out frames, against 43% for the default `video_weizmann`,
# at about a tenth of the speed less (99.5 frames/s against 110.8 in one run of
# bench/video_speed.py), which is why it is not the default:
#   motiongen video --checkpoint video_weizmann_limb ...
# Reproduces src/motiongen/pretrained/video_weizmann_limb (81 min here, 2 threads; needs `posenet_weizmann`):
#   motiongen train --config configs/video_weizmann_limb.yaml
base: video_weizmann.yaml
model:
  limb_warp: true
train:
  out_dir: runs/video_weizmann_limb
