# + GCN decoder (Terauchi & Yanai).
base: a2m_humanact12.yaml
model:
  decoder: gcn
  gcn_features: 16
train:
  out_dir: runs/a2m_gcn_humanact12
