# The shipped HumanAct12 generator (`--checkpoint humanact12`): Action2Motion + the extension's
# initial pose generator and GCN decoder (Terauchi & Yanai), trained in fifteen phases, 103,000
# steps of batch 128 (about 15 hours on this 2-core CPU). One command runs them all in order:
#   motiongen train --config configs/a2m_humanact12.yaml
#   torchrun --standalone --nproc_per_node 2 -m motiongen train --config configs/a2m_humanact12.yaml
# (2 processes x 1 thread is ~30% faster here than 1 process x 2 threads). Phase k runs in
# runs/a2m_humanact12/NN_stageK/ from phase k-1's weights; rerunning the command (or
# `--resume runs/a2m_humanact12`) skips finished phases and resumes a killed one exactly;
# `--until stage1` stops after a phase. The shipped weights are phase 15's; their config.json
# records all fifteen runs (tests/test_recipes.py checks this file resolves to exactly those).
# Why each phase exists, the rule it had to meet and what it scored: docs/experiments.md.
data:
  path: ${MOTIONGEN_DATA}/humanact12
  length: 60
  scale: 1.0
model:
  name: a2m
  hidden: 128
  latent: 30
  kl_weight: 1.0e-4  # published position-based setting
  own_prediction_ratio: 0.6
  initial_pose_generator: true
  decoder: gcn
  gcn_features: 16
train:
  batch_size: 128
  lr: 1.0e-3
  schedule: cosine
  warmup_steps: 100
  grad_clip: 1.0
  log_every: 100
  ckpt_every: 500
  threads: 1
  out_dir: runs/a2m_humanact12
phases:
  - name: stage1  # 127.6 min (2 processes x 1 thread)
    train: {steps: 20000, seed: 0}
  - name: stage2  # the published lr 2e-4, KL of the released Lie model (1e-3); 71.2 min
    model: {kl_weight: 1.0e-3}
    train: {steps: 6000, lr: 2.0e-4, seed: 1, eval_every: 1000, eval_evaluator: humanact12}
  - name: stage3  # 36.7 min
    train: {steps: 4000, lr: 1.0e-4, seed: 2}
  - name: stage4  # 79.6 min
    train: {steps: 8000, seed: 3}
  - name: stage5  # 88.1 min
    train: {steps: 9000, seed: 4, eval_every: 1500}
  - name: stage6  # 28.4 min (torchrun, 2 processes)
    train: {steps: 5000, seed: 5, eval_every: 0}
  - name: stage7  # 44.8 min
    train: {seed: 6}
  - name: stage8  # KL 3e-3 and GlocalNet's motion-flow term; 48.2 min
    model: {kl_weight: 3.0e-3, velocity_weight: 1.0}
    train: {seed: 7}
  - name: stage9  # 21.4 min (torchrun)
    train: {steps: 4000, seed: 8}
  - name: stage10  # 51.0 min
    model: {kl_weight: 1.0e-2}
    train: {steps: 5000, seed: 9}
  - name: stage11  # 52.2 min
    train: {seed: 10}
  - name: stage12  # 28.9 min (torchrun)
    train: {steps: 4000, lr: 2.0e-4, seed: 11}
  - name: stage13  # 80.6 min
    train: {steps: 8000, seed: 12}
  - name: stage14  # 31.6 min (torchrun)
    train: {steps: 5000, seed: 13}
  - name: stage15  # 71.3 min (torchrun); the shipped weights
    train: {steps: 10000, seed: 14}
