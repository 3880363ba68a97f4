# CORAL-VLAD at the paper's sizes (112x112 image, ResNet18 + FPN 256, structural 64..256,
# NetVLAD K=64, MLP 1024 -> 256). About 10 GFLOPs per descriptor: training it on a 2-core CPU
# takes days (FACTS.md section 7); use it on a bigger machine. Keys: docs/net.md.
model:
  preset: paper
  variant: con-four
elevation:
  image: {rows: 80, cols: 80, cell_size_m: 0.5, forward: true}
training:
  seed: 1
  threads: 2
  epochs: 30
  stage1_epochs: 5
  batches_per_epoch: 100
  groups_per_batch: 8
  hard_negatives_per_group: 3
  hard_pool: 10
  learning_rate: 0.0005
  lr_decay: 0.95
  weight_decay: 0.0001
  frame_step: 1
  val_runs: []
  val_distance_m: 25
  tuples: {positive_distance_m: 10, positive_heading_deg: 30, negative_distance_m: 50,
           positives: 2, negatives: 18, positives_from_same_run: false}
  loss: {alpha: 0.5, beta: 0.2, second_term: negatives}
  augment: {enabled: true, brightness: 0.3, contrast: 0.3, saturation: 0.3, crop_min_scale: 0.85}
