# + initial pose generator (Terauchi & Yanai).
base: a2m_humanact12.yaml
model:
  initial_pose_generator: true
train:
  out_dir: runs/a2m_ipg_humanact12
