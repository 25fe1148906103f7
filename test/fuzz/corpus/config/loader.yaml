loader:
  window: 16          # frames per training sample (reference offline_wall_config.n_steps)
  batch_size: 64
  seed: 0
  normalize: true     # per-frame min-max + per-channel standardisation (reference data.normalize)
