#include "tools/train/Samples.hpp"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "common/core/AtomicFile.hpp"
#include "common/core/ProgressBar.hpp"
#include "common/dataset/Dataset.hpp"
#include "common/elevation/ObservationBuilder.hpp"
#include "common/net/ModelFile.hpp"

namespace coral::train {
namespace fs = std::filesystem;
namespace {

constexpr char kMagic[8] = {'C', 'O', 'R', 'A', 'L', 'S', 'C', '2'};

uint64_t CacheKey(const TrainConfig& c, const RunInfo& run) {
    std::string key =
        c.elevation_yaml + "|" + std::to_string(c.model.image_width) + "x" +
        std::to_string(c.model.image_height) + "|" + std::to_string(c.model.elevation_rows) + "x" +
        std::to_string(c.model.elevation_cols) + "|" + std::to_string(c.frame_step) + "|" +
        std::to_string(c.accumulate_from) + "|" + run.name + "|" + std::to_string(run.num_frames);
    return net::Fnv1a64(key.data(), key.size());
}

struct Sizes {
    size_t image, cells;
};
Sizes SizesOf(const NetConfig& m) {
    return {static_cast<size_t>(m.image_width) * m.image_height * 3,
            static_cast<size_t>(m.elevation_rows) * m.elevation_cols};
}

bool ReadCache(const std::string& path, uint64_t key, const NetConfig& m, SampleSet& out,
               int dataset, const RunInfo& run) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    char magic[8];
    uint64_t stored = 0;
    uint32_t count = 0;
    if (!in.read(magic, 8) || std::memcmp(magic, kMagic, 8) != 0) return false;
    if (!in.read(reinterpret_cast<char*>(&stored), 8) || stored != key) return false;
    if (!in.read(reinterpret_cast<char*>(&count), 4)) return false;
    const Sizes sz = SizesOf(m);
    SampleSet set;
    for (uint32_t i = 0; i < count; ++i) {
        SampleMeta meta;
        meta.dataset = dataset;
        meta.run = run.name;
        meta.condition = run.condition;
        double pose[16];
        PreparedSample s;
        s.image_rgb.create(m.image_height, m.image_width, CV_8UC3);
        s.elevation.create(m.elevation_rows, m.elevation_cols, CV_8UC1);
        s.grid_xy.resize(2 * sz.cells);
        s.mask.resize(sz.cells);
        in.read(reinterpret_cast<char*>(&meta.frame), 4);
        in.read(reinterpret_cast<char*>(pose), sizeof(pose));
        in.read(reinterpret_cast<char*>(s.image_rgb.data), sz.image);
        in.read(reinterpret_cast<char*>(s.elevation.data), sz.cells);
        in.read(reinterpret_cast<char*>(s.grid_xy.data()), 2 * sz.cells * sizeof(float));
        in.read(reinterpret_cast<char*>(s.mask.data()), sz.cells);
        if (!in) return false;
        meta.T_world_lidar.matrix() = Eigen::Map<Eigen::Matrix4d>(pose);
        set.meta.push_back(meta);
        set.samples.push_back(std::move(s));
    }
    out.Append(std::move(set));
    return true;
}

Status WriteCache(const std::string& path, uint64_t key, const NetConfig& m, const SampleSet& set) {
    std::string bytes(kMagic, 8);
    auto pod = [&bytes](const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); };
    const uint32_t count = static_cast<uint32_t>(set.size());
    pod(&key, 8);
    pod(&count, 4);
    const Sizes sz = SizesOf(m);
    for (size_t i = 0; i < set.size(); ++i) {
        const SampleMeta& meta = set.meta[i];
        const PreparedSample& s = set.samples[i];
        Eigen::Matrix4d pose = meta.T_world_lidar.matrix();
        pod(&meta.frame, 4);
        pod(pose.data(), 16 * sizeof(double));
        pod(s.image_rgb.data, sz.image);
        pod(s.elevation.data, sz.cells);
        pod(s.grid_xy.data(), 2 * sz.cells * sizeof(float));
        pod(s.mask.data(), sz.cells);
    }
    return WriteFileAtomically(path, bytes.data(), bytes.size());
}

Result<SampleSet> BuildRun(const Dataset& dataset, const RunInfo& run, const TrainConfig& c,
                           int dataset_index, ProgressBar* progress) {
    ObservationConfig observation = c.observation;
    observation.geometry = false;  // the network's input only
    ObservationBuilder builder(observation);
    SampleSet set;
    for (int i = c.accumulate_from; i < run.num_frames; ++i) {
        const bool use = (i - c.accumulate_from) % c.frame_step == 0;
        Result<Frame> frame = dataset.Load(run.name, i, use ? kFrameAll : kFrameCloud);
        if (!frame.ok()) return frame.status();
        if (Status s = builder.AddScan(frame->cloud, frame->T_world_lidar, frame->stamp); !s.ok())
            return Status::BadInput("run " + run.name + " frame " + std::to_string(i) + ": " +
                                    s.message());
        if (progress) progress->Advance(1, "");
        if (!use) continue;
        if (!frame->image.empty()) {
            Status s = builder.SetCamera(frame->image, frame->intrinsics, frame->T_lidar_camera,
                                         frame->stamp);
            if (!s.ok())
                return Status::BadInput("run " + run.name + " frame " + std::to_string(i) + ": " +
                                        s.message());
        }
        Result<PlaceObservation> obs = builder.Build();
        if (!obs.ok()) return obs.status();
        Result<PreparedSample> prepared = Prepare(obs.value(), c.model);
        if (!prepared.ok())
            return Status::BadInput("run " + run.name + " frame " + std::to_string(i) + ": " +
                                    prepared.status().message());
        SampleMeta meta;
        meta.dataset = dataset_index;
        meta.run = run.name;
        meta.condition = run.condition;
        meta.frame = i;
        meta.T_world_lidar = frame->T_world_lidar;
        set.meta.push_back(meta);
        set.samples.push_back(std::move(prepared).value());
    }
    return set;
}

}  // namespace

void SampleSet::Append(SampleSet&& other) {
    for (auto& m : other.meta) meta.push_back(std::move(m));
    for (auto& s : other.samples) samples.push_back(std::move(s));
}

Result<std::vector<std::string>> DatasetRuns(const std::string& dir) {
    Result<std::shared_ptr<Dataset>> dataset = Dataset::Open(dir);
    if (!dataset.ok()) return dataset.status();
    std::vector<std::string> names;
    for (const auto& r : dataset.value()->runs()) names.push_back(r.name);
    return names;
}

Result<SampleSet> LoadOrBuildSamples(const SampleSource& source, const TrainConfig& c,
                                     const std::string& cache_dir, bool show_progress) {
    Result<std::shared_ptr<Dataset>> opened = Dataset::Open(source.dataset_dir);
    if (!opened.ok()) return opened.status();
    const Dataset& dataset = *opened.value();
    const std::string dir =
        cache_dir.empty() ? (fs::path(source.dataset_dir) / ".coral_cache").string() : cache_dir;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return Status::BadInput("cannot create cache directory " + dir + ": " + ec.message());
    SampleSet all;
    for (const RunInfo& run : dataset.runs()) {
        if (!source.runs.empty() &&
            std::find(source.runs.begin(), source.runs.end(), run.name) == source.runs.end())
            continue;
        const uint64_t key = CacheKey(c, run);
        const std::string path = (fs::path(dir) / ("samples_" + run.name + ".bin")).string();
        if (ReadCache(path, key, c.model, all, source.dataset_index, run)) continue;
        std::unique_ptr<ProgressBar> progress;
        if (show_progress)
            progress = std::make_unique<ProgressBar>(
                "observations " + run.name + " (" + run.condition + ")",
                run.num_frames - c.accumulate_from, "frames");
        Result<SampleSet> built = BuildRun(dataset, run, c, source.dataset_index, progress.get());
        if (progress) progress->Finish("");
        if (!built.ok())
            return Status(built.status().code(),
                          source.dataset_dir + ": " + built.status().message());
        if (Status s = WriteCache(path, key, c.model, built.value()); !s.ok()) return s;
        all.Append(std::move(built).value());
    }
    if (all.size() == 0)
        return Status::BadInput(source.dataset_dir + ": no samples (check --runs and frame_step)");
    return all;
}

}  // namespace coral::train
