# The pose-guided video GAN on Weizmann (Huang, Xu & Ni 2019, section 3.3; `models/posegan.py`):
# frames of a person in a reference image, in target 2D poses, with the cross-space constraints.
# Trained on the training persons only (data.split=train: p02, p04 and p06 are held out), pairs of
# frames of one clip with detected poses. The paper's settings: least-squares GAN, a pool of the
# last 50 fakes, Adam 1e-4 (betas 0.5, 0.999), batch 10, Xavier init, L1 to the real frame
# (Eq. 14), the pose network's consistency term (Eq. 12) and the identity classifier's (Eq. 15),
# both from the frozen critic `posenet_weizmann` (configs/posenet_weizmann.yaml). Beyond the paper,
# chosen by the ablation in docs/video.md: the warping generator (flow + occlusion mask + residual,
# started as the copied reference), a 3x3 first layer (the 7x7 one costs half the generator's
# time), a lighter ResNet than the paper's (16 filters, 4 blocks), and the learning rate decayed
# linearly to 0 over the second half of 10,000 steps, as Zhu et al. 2017 train theirs. One command:
# The GP smoothness term (Eq. 13) and Algorithm 1's GPDM refits are options (model.smooth_weight,
# model.gpdm, model.rounds), measured in the ablation and not adopted (docs/video.md); so are an SSIM
# term (model.ssim_weight, run 7), a background plate (model.plate, run 9), a plate the
# generator paints itself (model.learned_plate, run 12) and the reference's parts moved by their
# bones (model.limb_warp, runs 16-18: shipped as video_weizmann_limb, configs/video_weizmann_limb.yaml,
# which meets the median pose line and not, in its speed run, the 100 frames/s one).
#   motiongen train --config configs/video_weizmann.yaml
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
  out_dir: runs/video_weizmann
