#pragma once
// Settings of `coral train` (configs/train/*.yaml, `training:` section), with the model
// (`model:`) and the observation pipeline shared with the server (`elevation:`).
#include <cstdint>
#include <string>
#include <vector>

#include "common/elevation/ObservationBuilder.hpp"
#include "common/net/NetConfig.hpp"

namespace coral::train {

// Training tuples from ground-truth poses (paper Sec. III-C).
struct TupleConfig {
    double positive_distance_m = 10.0;   // positives closer than this ...
    double positive_heading_deg = 30.0;  // ... and with a heading difference below this
    double negative_distance_m = 50.0;   // negatives farther than this
    int positives = 2;
    int negatives = 18;
    bool positives_from_same_run = false;  // false: positives come from other runs (conditions)
};

// Lazy quadruplet loss (paper Eq. 5).
struct LossConfig {
    double alpha = 0.5;  // margin of the anchor-negative term
    double beta = 0.2;   // margin of the second (neg*) term
    // Second term: "negatives" = max_k [beta + d(a,p+) - d(neg*, neg_k)]+ as in the lazy
    // quadruplet loss the paper cites (PointNetVLAD); "anchor" = [beta + d(a,p+) - d(a,neg*)]+
    // as Eq. 5 is typeset.
    std::string second_term = "negatives";
    // "euclidean" = plain descriptor distance; "squared" = squared distance as in PointNetVLAD.
    // Untrained descriptors are nearly alike, and there the squared distance's gradient 2(a - b)
    // vanishes: training sat at loss alpha + beta (measured: docs/net.md, training section),
    // while the plain distance's gradient keeps unit size.
    std::string distance = "euclidean";
};

struct AugmentConfig {
    bool enabled = true;
    double brightness = 0.3;  // factor drawn from [1 - b, 1 + b]
    double contrast = 0.3;    // blend with the mean grey
    double saturation = 0.3;  // blend with the grey image
    double crop_min_scale =
        0.85;  // random crop of this fraction of the image (1 = none), grid moved with it
    // Random yaw rotation of the structural input about the robot, uniform in +-yaw_deg
    // (0 = none, 180 = any heading), with the projection grid rotated alongside so each cell
    // keeps its camera pixel. Needs a robot-centred window (elevation.image.forward: false).
    double yaw_deg = 0.0;
};

struct TrainConfig {
    NetConfig model;
    ObservationConfig observation;
    TupleConfig tuples;
    LossConfig loss;
    AugmentConfig augment;
    uint64_t seed = 1;
    int threads = 2;  // libtorch intra-op threads
    int epochs = 30;
    int stage1_epochs = 5;  // random negatives; later epochs mine hard negatives
    int batches_per_epoch = 40;
    int groups_per_batch = 6;          // anchors per batch (each with its positives and neg*)
    int hard_negatives_per_group = 3;  // stage 2: mined negatives added to the batch per anchor
    int hard_pool = 10;                // stage 2: nearest negatives kept per anchor when mining
    double learning_rate = 1e-3;
    double lr_decay = 0.95;  // multiplied into the learning rate after every epoch
    double weight_decay = 1e-4;
    int frame_step = 1;                 // every n-th frame of a run becomes a sample
    int accumulate_from = 0;            // first frame fused into the elevation map of a run
    std::vector<std::string> val_runs;  // held-out runs; empty = the last run of the first dataset
    double val_distance_m = 25.0;       // a retrieved place within this distance is correct
    // Which validation recall@1 picks the saved model: "all" run pairs, or "same" = only pairs
    // driven the same way (a model trained for same-direction revisits; reversed pairs would
    // otherwise decide by noise).
    std::string select_on = "all";
    std::string elevation_yaml;  // the `elevation:` section as given (stored with the model)
};

}  // namespace coral::train
