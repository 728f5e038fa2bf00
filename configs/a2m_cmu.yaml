# Action2Motion on the CMU 8-action set: 100-frame windows, positions divided by 20 (PROTOCOL §1).
# 500 steps: the smoke-level model shipped first; cmu_stage1.yaml (the shipped one) builds on it.
base: a2m_humanact12.yaml
data:
  path: ${MOTIONGEN_DATA}/cmu_a2m
  length: 100
  scale: 0.05
train:
  steps: 500
  out_dir: runs/a2m_cmu
