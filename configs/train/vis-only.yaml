# CORAL-VLAD "lite" vis-only baseline (models/coral-lite-vis-only.coral, models/README.md): NetVLAD
# over the camera features alone, same-direction positives (a camera facing the other way cannot
# match a reversed pass). From random weights, or with positives from other runs only, it sat at
# the collapse plateau (loss alpha + beta, spread < 0.01): it starts from the fused model's visual
# stream (`--init models/coral-lite-forward.coral`) and also takes positives from the same run.
# `coral train --dataset DIR ... --val-dataset DIR --config configs/train/vis-only.yaml
#   --init models/coral-lite-forward.coral --out MODEL`
model:
  preset: lite            # 64x64 image, quarter-width streams, NetVLAD K=32
  variant: vis-only      # NetVLAD over the camera features alone (a baseline beside the default)
  mlp_hidden: 0           # one linear layer 2048 -> 256 (measured faster to train than 512-hidden)
elevation:                # same keys (and defaults) as the server's elevation section
  # 80 m x 80 m centred on the robot (docs/net.md): the paper's 40 m window at 0.5 m missed
  # about 2% of same-direction revisits on the test town, this one 0.3% (models/README.md)
  image: {rows: 80, cols: 80, cell_size_m: 1.0, forward: false}
training:
  seed: 1
  threads: 1
  epochs: 12              # the shipped file is the best of these by validation (epoch 8)
  stage1_epochs: 3        # random negatives first, then hard negatives mined every epoch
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
           positives: 2, negatives: 18, positives_from_same_run: true}
  loss: {alpha: 0.5, beta: 0.2, second_term: negatives, distance: euclidean}
  augment: {enabled: true, brightness: 0.3, contrast: 0.3, saturation: 0.3, crop_min_scale: 0.85, yaw_deg: 0}
