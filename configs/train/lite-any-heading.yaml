# CORAL-VLAD "lite" for revisits in any direction: reversed passes are positives and the
# structural input turns by a random yaw (models/coral-lite-any-heading.coral, models/README.md),
# fine-tuned from the same-direction model:
# `coral train --dataset DIR --config configs/train/lite-any-heading.yaml \
#    --init models/coral-lite.coral --out MODEL`
# Keys: docs/net.md.
model:
  preset: lite            # 64x64 image, quarter-width streams, NetVLAD K=32
  variant: con-four       # con-four | sum-four | con-first | sum-first | ele-only | vis-only
  mlp_hidden: 0           # one linear layer 2048 -> 256 (measured faster to train than 512-hidden)
elevation:                # same keys (and defaults) as the server's elevation section
  image: {rows: 80, cols: 80, cell_size_m: 1.0, forward: false}  # as lite.yaml (--init needs it)
training:
  seed: 1
  threads: 2
  epochs: 6               # the shipped model is epoch 2, the best by validation
  stage1_epochs: 1        # hard negatives from epoch 2 (the --init model already separates places)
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
  select_on: all          # same-direction and reversed pairs both count
  tuples: {positive_distance_m: 10, positive_heading_deg: 180, negative_distance_m: 50,
           positives: 2, negatives: 18, positives_from_same_run: false}
  loss: {alpha: 0.5, beta: 0.2, second_term: negatives, distance: euclidean}
  augment: {enabled: true, brightness: 0.3, contrast: 0.3, saturation: 0.3, crop_min_scale: 0.85, yaw_deg: 180}
