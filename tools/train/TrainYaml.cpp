#include "tools/train/TrainYaml.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>
#include <sstream>

#include "common/elevation/ElevationYaml.hpp"
#include "common/net/NetYaml.hpp"

namespace coral::train {
namespace {

template <typename T>
Status Read(const YAML::Node& node, const std::string& where, const char* key, T& out) {
    const YAML::Node v = node[key];
    if (!v) return Status::Ok();
    try {
        out = v.as<T>();
    } catch (const YAML::Exception& e) {
        return Status::BadInput(where + "." + key + ": " + e.what());
    }
    return Status::Ok();
}

Status CheckKeys(const YAML::Node& node, const std::string& where,
                 const std::set<std::string>& keys) {
    if (!node) return Status::Ok();
    if (!node.IsMap()) return Status::BadInput(where + " must be a mapping");
    for (const auto& kv : node) {
        const std::string key = kv.first.as<std::string>();
        if (!keys.count(key)) return Status::BadInput(where + ": unknown key '" + key + "'");
    }
    return Status::Ok();
}

}  // namespace

Status Validate(const TrainConfig& c) {
    if (c.model.structural_turns > 1 && c.model.elevation_forward)
        return Status::BadInput(
            "model.structural_turns turns the window about its centre: it needs a robot-centred "
            "window (elevation.image.forward: false)");
    const TupleConfig& t = c.tuples;
    if (t.positive_distance_m <= 0 || t.negative_distance_m <= t.positive_distance_m)
        return Status::BadInput(
            "training.tuples: need 0 < positive_distance_m < negative_distance_m");
    if (t.positive_heading_deg <= 0 || t.positive_heading_deg > 180)
        return Status::BadInput("training.tuples.positive_heading_deg must be in (0, 180]");
    if (t.positives < 1 || t.negatives < 1)
        return Status::BadInput("training.tuples: positives and negatives must be >= 1");
    if (c.loss.alpha < 0 || c.loss.beta < 0)
        return Status::BadInput("training.loss: margins must be >= 0");
    if (c.loss.second_term != "negatives" && c.loss.second_term != "anchor")
        return Status::BadInput("training.loss.second_term must be 'negatives' or 'anchor'");
    if (c.loss.distance != "squared" && c.loss.distance != "euclidean")
        return Status::BadInput("training.loss.distance must be 'squared' or 'euclidean'");
    const AugmentConfig& a = c.augment;
    if (a.brightness < 0 || a.brightness >= 1 || a.contrast < 0 || a.contrast >= 1 ||
        a.saturation < 0 || a.saturation >= 1)
        return Status::BadInput(
            "training.augment: brightness, contrast, saturation must be in [0, 1)");
    if (a.crop_min_scale <= 0.3 || a.crop_min_scale > 1)
        return Status::BadInput("training.augment.crop_min_scale must be in (0.3, 1]");
    if (a.yaw_deg < 0 || a.yaw_deg > 180)
        return Status::BadInput("training.augment.yaw_deg must be in [0, 180]");
    if (a.yaw_deg > 0 && c.observation.image.forward)
        return Status::BadInput(
            "training.augment.yaw_deg needs a robot-centred window (elevation.image.forward: "
            "false): a window ahead of the robot would rotate out of itself");
    if (c.threads < 1) return Status::BadInput("training.threads must be >= 1");
    if (c.epochs < 1 || c.stage1_epochs < 0)
        return Status::BadInput("training.epochs must be >= 1, stage1_epochs >= 0");
    if (c.batches_per_epoch < 1 || c.groups_per_batch < 2)
        return Status::BadInput(
            "training: batches_per_epoch >= 1 and groups_per_batch >= 2 needed");
    if (c.hard_negatives_per_group < 0 || c.hard_pool < c.hard_negatives_per_group)
        return Status::BadInput("training: need 0 <= hard_negatives_per_group <= hard_pool");
    if (c.learning_rate <= 0 || c.lr_decay <= 0 || c.lr_decay > 1 || c.weight_decay < 0)
        return Status::BadInput(
            "training: learning_rate > 0, lr_decay in (0, 1], weight_decay >= 0 needed");
    if (c.frame_step < 1 || c.accumulate_from < 0)
        return Status::BadInput("training.frame_step must be >= 1");
    if (c.val_distance_m <= 0) return Status::BadInput("training.val_distance_m must be > 0");
    if (c.select_on != "all" && c.select_on != "same")
        return Status::BadInput("training.select_on must be 'all' or 'same'");
    if (c.observation.image.rows != c.model.elevation_rows ||
        c.observation.image.cols != c.model.elevation_cols)
        return Status::BadInput(
            "elevation.image rows/cols (" + std::to_string(c.observation.image.rows) + "x" +
            std::to_string(c.observation.image.cols) + ") must equal model.elevation_rows/cols (" +
            std::to_string(c.model.elevation_rows) + "x" + std::to_string(c.model.elevation_cols) +
            ")");
    return Status::Ok();
}

Result<TrainConfig> TrainConfigFromYamlText(const std::string& text) {
    TrainConfig c;
    try {
        const YAML::Node root = YAML::Load(text);
        if (Status s = CheckKeys(root, "config", {"model", "elevation", "training"}); !s.ok())
            return s;
        Result<NetConfig> model = NetConfigFromYaml(root["model"]);
        if (!model.ok()) return model.status();
        c.model = model.value();
        if (root["elevation"]) {
            Result<ObservationConfig> obs =
                ObservationConfigFromYaml(root["elevation"], "elevation");
            if (!obs.ok()) return obs.status();
            c.observation = obs.value();
            // The elevation section defines the window; the model records it so that the server,
            // build-map and eval build the same images.
            c.model.elevation_cell_size_m = c.observation.image.cell_size_m;
            c.model.elevation_forward = c.observation.image.forward;
            YAML::Emitter e;
            e << root["elevation"];
            c.elevation_yaml = e.c_str();
        }
        const YAML::Node t = root["training"];
        const std::string w = "training";
        Status s =
            CheckKeys(t, w,
                      {"seed", "threads", "epochs", "stage1_epochs", "batches_per_epoch",
                       "groups_per_batch", "hard_negatives_per_group", "hard_pool", "learning_rate",
                       "lr_decay", "weight_decay", "frame_step", "accumulate_from", "val_runs",
                       "val_distance_m", "select_on", "tuples", "loss", "augment"});
        if (s.ok() && t) {
            if (s.ok()) s = Read(t, w, "seed", c.seed);
            if (s.ok()) s = Read(t, w, "threads", c.threads);
            if (s.ok()) s = Read(t, w, "epochs", c.epochs);
            if (s.ok()) s = Read(t, w, "stage1_epochs", c.stage1_epochs);
            if (s.ok()) s = Read(t, w, "batches_per_epoch", c.batches_per_epoch);
            if (s.ok()) s = Read(t, w, "groups_per_batch", c.groups_per_batch);
            if (s.ok()) s = Read(t, w, "hard_negatives_per_group", c.hard_negatives_per_group);
            if (s.ok()) s = Read(t, w, "hard_pool", c.hard_pool);
            if (s.ok()) s = Read(t, w, "learning_rate", c.learning_rate);
            if (s.ok()) s = Read(t, w, "lr_decay", c.lr_decay);
            if (s.ok()) s = Read(t, w, "weight_decay", c.weight_decay);
            if (s.ok()) s = Read(t, w, "frame_step", c.frame_step);
            if (s.ok()) s = Read(t, w, "accumulate_from", c.accumulate_from);
            if (s.ok()) s = Read(t, w, "val_runs", c.val_runs);
            if (s.ok()) s = Read(t, w, "val_distance_m", c.val_distance_m);
            if (s.ok()) s = Read(t, w, "select_on", c.select_on);
            const YAML::Node tu = t["tuples"];
            const std::string wt = w + ".tuples";
            if (s.ok())
                s = CheckKeys(tu, wt,
                              {"positive_distance_m", "positive_heading_deg", "negative_distance_m",
                               "positives", "negatives", "positives_from_same_run"});
            if (s.ok() && tu) {
                if (s.ok()) s = Read(tu, wt, "positive_distance_m", c.tuples.positive_distance_m);
                if (s.ok()) s = Read(tu, wt, "positive_heading_deg", c.tuples.positive_heading_deg);
                if (s.ok()) s = Read(tu, wt, "negative_distance_m", c.tuples.negative_distance_m);
                if (s.ok()) s = Read(tu, wt, "positives", c.tuples.positives);
                if (s.ok()) s = Read(tu, wt, "negatives", c.tuples.negatives);
                if (s.ok())
                    s = Read(tu, wt, "positives_from_same_run", c.tuples.positives_from_same_run);
            }
            const YAML::Node lo = t["loss"];
            const std::string wl = w + ".loss";
            if (s.ok()) s = CheckKeys(lo, wl, {"alpha", "beta", "second_term", "distance"});
            if (s.ok() && lo) {
                if (s.ok()) s = Read(lo, wl, "alpha", c.loss.alpha);
                if (s.ok()) s = Read(lo, wl, "beta", c.loss.beta);
                if (s.ok()) s = Read(lo, wl, "second_term", c.loss.second_term);
                if (s.ok()) s = Read(lo, wl, "distance", c.loss.distance);
            }
            const YAML::Node au = t["augment"];
            const std::string wa = w + ".augment";
            if (s.ok())
                s = CheckKeys(au, wa,
                              {"enabled", "brightness", "contrast", "saturation", "crop_min_scale",
                               "yaw_deg"});
            if (s.ok() && au) {
                if (s.ok()) s = Read(au, wa, "enabled", c.augment.enabled);
                if (s.ok()) s = Read(au, wa, "brightness", c.augment.brightness);
                if (s.ok()) s = Read(au, wa, "contrast", c.augment.contrast);
                if (s.ok()) s = Read(au, wa, "saturation", c.augment.saturation);
                if (s.ok()) s = Read(au, wa, "crop_min_scale", c.augment.crop_min_scale);
                if (s.ok()) s = Read(au, wa, "yaw_deg", c.augment.yaw_deg);
            }
        }
        if (!s.ok()) return s;
    } catch (const YAML::Exception& e) {
        return Status::BadInput(std::string("training config is not valid YAML: ") + e.what());
    }
    if (Status v = Validate(c); !v.ok()) return v;
    return c;
}

Result<TrainConfig> LoadTrainConfig(const std::string& path) {
    std::ifstream in(path);
    if (!in) return Status::NotFound("cannot open training config " + path);
    std::stringstream ss;
    ss << in.rdbuf();
    Result<TrainConfig> c = TrainConfigFromYamlText(ss.str());
    if (!c.ok()) return Status(c.status().code(), path + ": " + c.status().message());
    return c;
}

}  // namespace coral::train
