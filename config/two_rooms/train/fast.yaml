# The CPU-fast Two-Rooms world model (ours): a 3-layer strided CNN to a 32-d latent and a residual MLP predictor that
# takes 3 actions per call. It trains and plans an order of magnitude faster than the paper's IMPALA + GRU on 2 CPU
# cores (docs/models.md). Losses and normalisation are the reference's seqlen90_3M recipe except the time-similarity
# coefficient, 30 instead of 0.74: at our short CPU schedule it is what gives the latent a goal cost that follows the
# path through the door (docs/evaluation.md has the sweep, the 3-seed results and their commands).
name: fast
env: two_rooms
eval_config: ../eval/fast.yaml   # the planner its results are measured with; pldm_controller plans with it by default
data:
  generate: ../datasets/good_quality.yaml   # generated into <output>/dataset.npz on first use
  transitions: 300000   # the good-quality generator at a tenth of the paper's 3M (3000 x 64 windows see it ~2x)
loader:
  window: 16          # frames per training sample (reference offline_wall_config.n_steps)
  batch_size: 64
  seed: 0
  normalize: true     # per-frame min-max + per-channel standardisation (reference data.normalize)
model:
  encoder: fast_cnn
  predictor: mlp
  latent_dim: 32
  hidden: 128         # predictor width: the re-plan cost is ~linear in it
  fast_channels: 32
  ensemble: 1
  tie_ln: true        # the predictor's output LayerNorm is the encoder's (as the reference's tie_backbone_ln)
  action_chunk: 3     # ours: one predictor call per 3 actions (a 96-step plan is 32 calls; it divides window - 1 = 15)
loss:
  sim: 1.0
  std: 3.9843
  cov: 6.9238
  std_t: 0.24535
  cov_t: 0.0
  sim_t: 30.0                # ours (reference 0.74242): see the header
  idm: 1.072
  var_cov_all_steps: false   # reference: t = 0 only (paper: every t)
  idm_trained: false         # reference: frozen random IDM head (paper: trained)
  reduction: mean            # reference: means (paper: sums)
optim:
  base_lr: 0.004             # peak = base_lr * 64 / 256
  weight_decay: 1.0e-6
  warmup_fraction: 0.1
  epochs: 1
  extra_epoch: false
  max_steps: 3000            # reduced schedule (reference ~119k) that fits the 15-minute CPU budget
run:
  seed: 101
  threads: 1
  log_every: 100
  checkpoint_every: 250
  collapse_std: 0.05
probe:
  enabled: true
  epochs: 3
  batches_per_epoch: 100
  eval_batches: 16
