# CORAL-VLAD "lite" for same-direction revisits (models/coral-lite-forward.coral, the default
# until it was fine-tuned into the rotation-pooled one; the --init of configs/train/lite.yaml),
# trainable on a 2-core CPU in about 20 minutes (models/README.md).
# `coral train --dataset DIR --config configs/train/lite-forward.yaml --out MODEL`
# Keys: docs/net.md.
model:
  preset: lite            # 64x64 image, quarter-width streams, NetVLAD K=32
  variant: con-four       # con-four | sum-four | con-first | sum-first | ele-only | vis-only
  mlp_hidden: 0           # one linear layer 2048 -> 256 (measured faster to train than 512-hidden)
elevation:                # same keys (and defaults) as the server's elevation section
  # 80 m x 80 m centred on the robot (docs/net.md): the paper's 40 m window at 0.5 m missed
  # about 2% of same-direction revisits on the test town, this one 0.3% (models/README.md)
  image: {rows: 80, cols: 80, cell_size_m: 1.0, forward: false}
training:
  seed: 1
  threads: 2
  epochs: 7               # the shipped model is the best of these by validation (models/README.md)
  stage1_epochs: 4        # random negatives first, then hard negatives mined every epoch
  batches_per_epoch: 150
  groups_per_batch: 8     # anchors per batch; every far frame of the batch is a negative
  hard_negatives_per_group: 3
  hard_pool: 10
  learning_rate: 0.0003
  lr_decay: 0.9
  weight_decay: 0.0001
  frame_step: 1
  val_runs: []            # empty: hold out the last run of the first dataset
  val_distance_m: 25
  select_on: same         # pick the epoch by same-direction pairs (what this model is for)
  tuples: {positive_distance_m: 10, positive_heading_deg: 30, negative_distance_m: 50,
           positives: 2, negatives: 18, positives_from_same_run: false}
  loss: {alpha: 0.5, beta: 0.2, second_term: negatives, distance: euclidean}
  augment: {enabled: true, brightness: 0.3, contrast: 0.3, saturation: 0.3, crop_min_scale: 0.85, yaw_deg: 0}
