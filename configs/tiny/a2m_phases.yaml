# Smoke-test sizes of a two-phase recipe: phase 2 continues from phase 1's weights.
base: a2m.yaml
phases:
  - name: first
  - name: second
    model: {kl_weight: 1.0e-3}
    train: {steps: 4, lr: 5.0e-4, seed: 1}
