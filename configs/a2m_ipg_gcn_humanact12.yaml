# + initial pose generator + GCN decoder (Terauchi & Yanai): the shipped HumanAct12 model.
base: a2m_humanact12.yaml
model:
  initial_pose_generator: true
  decoder: gcn
  gcn_features: 16
train:
  out_dir: runs/a2m_ipg_gcn_humanact12
