# CORAL-VLAD "lite", the shipped default (models/coral-lite.coral): rotation pooling over half
# turns (`structural_turns: 2`, docs/net.md):
# the structural stream sees the window and its half turn, so a street driven the other way gives
# the same structural features; reversed passes are positives so that the camera's share (which
# sees the other side of the street then) learns to agree. Fine-tuned from the same-direction
# model (pooling adds no weights):
# `coral train --dataset DIR ... --config configs/train/lite.yaml \
#    --init models/coral-lite-forward.coral --out MODEL`   (models/README.md: data, epochs, time)
model:
  preset: lite
  variant: con-four
  mlp_hidden: 0
  structural_turns: 2
elevation:
  image: {rows: 80, cols: 80, cell_size_m: 1.0, forward: false}  # as lite.yaml (--init needs it)
training:
  seed: 1
  threads: 2
  epochs: 5
  stage1_epochs: 1        # hard negatives from epoch 2 (the --init model already separates places)
  batches_per_epoch: 150
  groups_per_batch: 8
  hard_negatives_per_group: 3
  hard_pool: 10
  learning_rate: 0.0003
  lr_decay: 0.9
  weight_decay: 0.0001
  frame_step: 1
  val_runs: []
  val_distance_m: 25
  select_on: all          # same-direction and reversed pairs both count
  tuples: {positive_distance_m: 10, positive_heading_deg: 180, negative_distance_m: 50,
           positives: 2, negatives: 18, positives_from_same_run: false}
  loss: {alpha: 0.5, beta: 0.2, second_term: negatives, distance: euclidean}
  # yaw: the pooling covers the half turn; small turns cover the rest of a revisit's heading change
  augment: {enabled: true, brightness: 0.3, contrast: 0.3, saturation: 0.3, crop_min_scale: 0.85, yaw_deg: 15}
