// `coral build-map` and `coral eval` as processes on a tiny simulated dataset with an untrained
// lite model: the map file loads, the JSON report holds the documented fields, --calibrate
// writes the model file, Scan Context needs no model, and bad options fail with clear messages.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/map/PlaceIndex.hpp"
#include "common/map/PlaceMap.hpp"
#include "common/net/DescriptorModel.hpp"
#include "common/net/NetYaml.hpp"
#include "tools/sim/SimDataset.hpp"

namespace fs = std::filesystem;
using namespace coral;

namespace {

struct Output {
    int rc = -1;
    std::string text;
};

Output RunCoral(const std::string& args) {
    const char* bin = std::getenv("CORAL_BIN_DIR");
    const std::string cmd = std::string(bin ? bin : "build/bin") + "/coral " + args + " 2>&1";
    Output out;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) return out;
    char buf[4096];
    while (size_t n = std::fread(buf, 1, sizeof(buf), p)) out.text.append(buf, n);
    const int status = ::pclose(p);
    out.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return out;
}

class MapEvalCommands : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = new fs::path(fs::temp_directory_path() /
                            ("coral_mapeval_" + std::to_string(::getpid())));
        fs::create_directories(*dir_);
        sim::SimOptions o = sim::SmallTestOptions();
        o.trajectory.frames = 14;
        o.reverse = true;
        ASSERT_TRUE(sim::WriteSimDataset(o, Dataset()).ok());
        auto model = DescriptorModel::CreateUntrained("lite", 1);
        ASSERT_TRUE(model.ok()) << model.status().ToString();
        ASSERT_TRUE((*model)->Save(Model()).ok());
        fingerprint_ = new std::string((*model)->info().fingerprint);
    }
    static void TearDownTestSuite() {
        fs::remove_all(*dir_);
        delete dir_;
        delete fingerprint_;
    }
    static std::string Dataset() { return (*dir_ / "ds").string(); }
    static std::string Model() { return (*dir_ / "lite.model").string(); }
    static std::string File(const std::string& name) { return (*dir_ / name).string(); }

    static fs::path* dir_;
    static std::string* fingerprint_;
};
fs::path* MapEvalCommands::dir_ = nullptr;
std::string* MapEvalCommands::fingerprint_ = nullptr;

TEST_F(MapEvalCommands, BuildMapWritesALoadableMap) {
    const std::string map = File("ref.map");
    const Output out = RunCoral("build-map --model " + Model() + " --dataset " + Dataset() +
                                " --runs 00 --out " + map + " --every-m 4 --threads 1");
    ASSERT_EQ(out.rc, 0) << out.text;
    auto loaded = LoadPlaceMap(map, 256);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_EQ(loaded->model_fingerprint, *fingerprint_);
    ASSERT_GE(loaded->places.size(), 3u);
    for (const Place& p : loaded->places) {
        EXPECT_EQ(p.run, "00");
        EXPECT_EQ(p.condition, "overcast");
        double norm = 0;
        for (float v : p.descriptor) norm += double(v) * v;
        EXPECT_NEAR(norm, 1.0, 1e-3);
    }
    // Kept places are at least 4 m apart along the route.
    for (size_t i = 1; i < loaded->places.size(); ++i)
        EXPECT_GE((loaded->places[i].T_world_lidar.translation() -
                   loaded->places[i - 1].T_world_lidar.translation())
                      .head<2>()
                      .norm(),
                  4.0 - 1e-9);
    EXPECT_NE(out.text.find("index: linear"), std::string::npos) << out.text;

    // coral map-view draws it, with a replay's queries; a replay file without queries, or with
    // a query lacking its position, is refused naming the file (and the query).
    const std::string replay = File("replay.json"), png = File("map-view.png");
    {
        std::ofstream(replay)
            << R"({"queries": [{"position": [0, 0, 0], "status": "OK", "hit": true,
            "top1": {"position": [1, 0, 0]}}, {"position": [5, 0, 0], "status": "TIMEOUT"}]})";
    }
    Output view = RunCoral("map-view --map " + map + " --replay " + replay + " --out " + png);
    ASSERT_EQ(view.rc, 0) << view.text;
    EXPECT_NE(view.text.find("2 queries"), std::string::npos) << view.text;
    EXPECT_TRUE(fs::exists(png));
    { std::ofstream(replay) << R"({"queries": [{"status": "OK"}]})"; }
    view = RunCoral("map-view --map " + map + " --replay " + replay + " --out " + png);
    EXPECT_NE(view.rc, 0);
    EXPECT_NE(view.text.find("replay.json: query 0"), std::string::npos) << view.text;
    { std::ofstream(replay) << R"({"sent": 3})"; }
    view = RunCoral("map-view --map " + map + " --replay " + replay + " --out " + png);
    EXPECT_NE(view.rc, 0);
    EXPECT_NE(view.text.find("no \"queries\" array"), std::string::npos) << view.text;

    const Output bad = RunCoral("build-map --model " + Model() + " --dataset " + Dataset() +
                                " --runs 07 --out " + map);
    EXPECT_NE(bad.rc, 0);
    EXPECT_NE(bad.text.find("07"), std::string::npos) << bad.text;
}

// `coral sim-map` renders, fuses and embeds the fixture's runs in memory: the map it writes holds
// the places `coral build-map` makes of the same runs written to disk, with the same
// descriptors (the poses differ only by the pose files' rounding).
TEST_F(MapEvalCommands, SimMapHoldsThePlacesBuildMapMakesOfTheWrittenRuns) {
    const std::string disk = File("disk.map"), live = File("live.map");
    const std::string common = " --model " + Model() + " --runs 01 --every-m 3 --threads 1";
    Output out = RunCoral("build-map --dataset " + Dataset() + common + " --out " + disk);
    ASSERT_EQ(out.rc, 0) << out.text;
    out = RunCoral("sim-map --small --frames 14 --reverse --conditions overcast,night" + common +
                   " --render-threads 2 --out " + live);
    ASSERT_EQ(out.rc, 0) << out.text;
    EXPECT_NE(out.text.find("index: linear"), std::string::npos) << out.text;
    auto a = LoadPlaceMap(disk, 256);
    auto b = LoadPlaceMap(live, 256);
    ASSERT_TRUE(a.ok()) << a.status().ToString();
    ASSERT_TRUE(b.ok()) << b.status().ToString();
    EXPECT_EQ(b->model_fingerprint, *fingerprint_);
    ASSERT_GE(a->places.size(), 3u);
    ASSERT_EQ(a->places.size(), b->places.size());
    for (size_t i = 0; i < a->places.size(); ++i) {
        const Place& p = a->places[i];
        const Place& q = b->places[i];
        EXPECT_EQ(p.run, q.run);
        EXPECT_EQ(q.condition, "night");
        EXPECT_EQ(p.frame, q.frame);
        EXPECT_LT((p.T_world_lidar.matrix() - q.T_world_lidar.matrix()).cwiseAbs().maxCoeff(),
                  1e-6);
        double dot = 0;
        for (size_t k = 0; k < p.descriptor.size(); ++k)
            dot += double(p.descriptor[k]) * q.descriptor[k];
        EXPECT_GT(dot, 0.9999) << "place " << i;
    }
    // Bad options are named; the dataset flag belongs to build-map.
    out = RunCoral("sim-map --small --conditions fog" + common + " --out " + File("fog.map"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("fog"), std::string::npos) << out.text;
    EXPECT_FALSE(fs::exists(File("fog.map")));
    out = RunCoral("sim-map --small --render-threads -1" + common + " --out " + File("x.map"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--render-threads"), std::string::npos) << out.text;
    out = RunCoral("build-map --precision int4 --dataset " + Dataset() + common + " --out " +
                   File("x.map"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--precision"), std::string::npos) << out.text;
    out = RunCoral("sim-map --small --dataset " + Dataset() + common + " --out " + File("x.map"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--dataset"), std::string::npos) << out.text;
    out = RunCoral("sim-map --small --runs 05" + common.substr(common.find(" --every-m")) +
                   " --model " + Model() + " --out " + File("x.map"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("05"), std::string::npos) << out.text;
    EXPECT_FALSE(fs::exists(File("x.map")));
}

TEST_F(MapEvalCommands, EvalWritesTheReportPlotAndCalibration) {
    const std::string json = File("eval.json"), png = File("eval.png");
    const std::string model = File("calibrated.model");
    fs::copy_file(Model(), model, fs::copy_options::overwrite_existing);
    const Output out = RunCoral("eval --model " + model + " --dataset " + Dataset() + " --json " +
                                json + " --plot " + png + " --calibrate --every-m 2 --threads 1");
    ASSERT_EQ(out.rc, 0) << out.text;
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const char* key :
         {"recall_at_1", "recall_at_1pct", "recall_at_n", "per_condition", "per_direction",
          "num_queries", "db_size", "descriptor", "model_fingerprint", "ms_per_descriptor",
          "open_set", "calibration", "pairs"})
        EXPECT_TRUE(j.contains(key)) << key;
    EXPECT_EQ(j["recall_at_n"].size(), 25u);
    EXPECT_EQ(j["descriptor"], "coral");
    EXPECT_EQ(j["model_fingerprint"], *fingerprint_);
    EXPECT_EQ(j["num_pairs"], 2);
    EXPECT_TRUE(j["per_condition"].contains("overcast"));
    EXPECT_TRUE(j["per_condition"].contains("night"));
    EXPECT_TRUE(j["per_direction"].contains("reverse"));  // run 01 drives the other way
    EXPECT_GT(j["ms_per_descriptor"].get<double>(), 0.0);
    EXPECT_GT(j["num_queries"].get<int>(), 0);
    const double r1 = j["recall_at_1"], r25 = j["recall_at_n"][24];
    EXPECT_LE(r1, r25);
    EXPECT_TRUE(fs::exists(png));
    ASSERT_TRUE(j["calibration"]["valid"].get<bool>()) << j["calibration"].dump();
    auto calibrated = DescriptorModel::Load(model);
    ASSERT_TRUE(calibrated.ok()) << calibrated.status().ToString();
    EXPECT_DOUBLE_EQ((*calibrated)->info().accept_distance,
                     j["calibration"]["accept_distance"].get<double>());
    EXPECT_DOUBLE_EQ((*calibrated)->info().confidence_scale,
                     j["calibration"]["confidence_scale"].get<double>());
    EXPECT_DOUBLE_EQ((*calibrated)->info().confidence_centre,
                     j["calibration"]["confidence_centre"].get<double>());
    EXPECT_EQ((*calibrated)->info().fingerprint, *fingerprint_);  // maps built with it stay valid
}

TEST_F(MapEvalCommands, VerifyKCalibratesTheVerificationAndPlotsPoseErrors) {
    const std::string json = File("pose.json"), png = File("pose-eval.png");
    // The shipped default's window (robot-centred, 1 m cells).
    const std::string model = File("verify-calibrated.model");
    NetConfig centred = *NetPreset("lite");
    centred.elevation_forward = false;
    centred.elevation_cell_size_m = 1.0;
    auto made = DescriptorModel::CreateUntrained(NetConfigToYamlText(centred), 2);
    ASSERT_TRUE(made.ok()) << made.status().ToString();
    ASSERT_TRUE((*made)->Save(model).ok());
    ASSERT_TRUE(WriteModelCalibration(model, 0.5, 2.0, 0.6, 0.31).ok());

    // A descriptor calibration keeps the verification threshold.
    const Output first = RunCoral("eval --model " + model + " --dataset " + Dataset() + " --json " +
                                  json + " --calibrate --threads 1");
    ASSERT_EQ(first.rc, 0) << first.text;
    auto after_first = DescriptorModel::Load(model);
    ASSERT_TRUE(after_first.ok());
    const ModelInfo descriptor_cal = (*after_first)->info();
    EXPECT_DOUBLE_EQ(descriptor_cal.verify_min_score, 0.31);

    // A verification calibration writes only its threshold, and --plot the pose histograms.
    const Output out = RunCoral("eval --model " + model + " --dataset " + Dataset() + " --json " +
                                json + " --plot " + png +
                                " --calibrate-verification --verify-k 2 --verify-precision 0.9 "
                                "--threads 1");
    ASSERT_EQ(out.rc, 0) << out.text;
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in);
    ASSERT_TRUE(j.contains("pose")) << j.dump();
    EXPECT_DOUBLE_EQ(j["pose"]["min_score"].get<double>(), 0.0);  // a calibration measures all
    EXPECT_EQ(j["pose"]["stop_after_verified"].get<int>(), 0);
    EXPECT_DOUBLE_EQ(j["pose"]["registrations_per_query"].get<double>(), 2.0);
    const nlohmann::json& cal = j["pose"]["calibration"];
    for (const char* key : {"min_score", "reached_target_precision", "verified", "precision",
                            "recall", "target_precision", "written_to"})
        EXPECT_TRUE(cal.contains(key)) << key << ": " << cal.dump();
    EXPECT_DOUBLE_EQ(cal["target_precision"].get<double>(), 0.9);
    auto calibrated = DescriptorModel::Load(model);
    ASSERT_TRUE(calibrated.ok()) << calibrated.status().ToString();
    EXPECT_DOUBLE_EQ((*calibrated)->info().verify_min_score, cal["min_score"].get<double>());
    EXPECT_DOUBLE_EQ((*calibrated)->info().accept_distance, descriptor_cal.accept_distance);
    EXPECT_DOUBLE_EQ((*calibrated)->info().confidence_scale, descriptor_cal.confidence_scale);
    EXPECT_EQ((*calibrated)->info().fingerprint, descriptor_cal.fingerprint);
    EXPECT_TRUE(fs::exists(File("pose-eval-pose.png"))) << out.text;

    // As the server: registration stops at the first verified candidate (at most K per query).
    const Output served = RunCoral("eval --model " + model + " --dataset " + Dataset() +
                                   " --json " + json + " --verify-k 2 --threads 1");
    ASSERT_EQ(served.rc, 0) << served.text;
    std::ifstream served_in(json);
    const nlohmann::json sj = nlohmann::json::parse(served_in);
    EXPECT_EQ(sj["pose"]["stop_after_verified"].get<int>(), 1);
    EXPECT_GE(sj["pose"]["registrations_per_query"].get<double>(), 1.0);
    EXPECT_LE(sj["pose"]["registrations_per_query"].get<double>(), 2.0);

    // Without --verify-k there is nothing to calibrate the verification on.
    const Output refused = RunCoral("eval --model " + model + " --dataset " + Dataset() +
                                    " --json " + json + " --calibrate-verification");
    EXPECT_NE(refused.rc, 0);
    EXPECT_NE(refused.text.find("--verify-k"), std::string::npos) << refused.text;
}

TEST_F(MapEvalCommands, ScanContextNeedsNoModel) {
    const std::string json = File("sc.json");
    const Output out =
        RunCoral("eval --descriptor scancontext --dataset " + Dataset() + " --json " + json);
    ASSERT_EQ(out.rc, 0) << out.text;
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["descriptor"], "scancontext");
    EXPECT_FALSE(j.contains("calibration"));
    EXPECT_GT(j["num_queries"].get<int>(), 0);
}

// bench-model on a dataset frame, built as the server builds it: a camera's projection reads a
// band of the visual map's rows, where a random input's reads them all.
TEST_F(MapEvalCommands, BenchModelTimesADatasetFrame) {
    const auto json_of = [](const Output& out) {
        const size_t at = out.text.find('{');  // after any warning on stderr
        return nlohmann::json::parse(out.text.substr(at == std::string::npos ? 0 : at));
    };
    Output out = RunCoral("bench-model --preset lite --seconds 0 --json --input-dataset " +
                          Dataset() + " --input-frame 10");
    ASSERT_EQ(out.rc, 0) << out.text;
    nlohmann::json j = json_of(out);
    EXPECT_EQ(j["input"], Dataset());
    EXPECT_TRUE(j["sampled_rows"].get<bool>());
    EXPECT_GT(j["visual_rows_read"].get<double>(), 0.0);
    EXPECT_LT(j["visual_rows_read"].get<double>(), 1.0);
    EXPECT_GT(j["median_ms_per_descriptor"].get<double>(), 0.0);
    const double read = j["visual_rows_read"].get<double>();
    out =
        RunCoral("bench-model --preset lite --seconds 0 --json --no-sampled-rows --input-dataset " +
                 Dataset() + " --input-frame 10");
    ASSERT_EQ(out.rc, 0) << out.text;
    j = json_of(out);
    EXPECT_FALSE(j["sampled_rows"].get<bool>());
    EXPECT_EQ(j["visual_rows_read"].get<double>(), read);  // what it reads, whatever is computed
    out = RunCoral("bench-model --preset lite --seconds 0 --json");
    ASSERT_EQ(out.rc, 0) << out.text;
    j = json_of(out);
    EXPECT_EQ(j["input"], "random");
    EXPECT_EQ(j["visual_rows_read"].get<double>(), 1.0);
    out = RunCoral("bench-model --preset lite --input-dataset " + Dataset() + " --input-run 77");
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("'77'"), std::string::npos) << out.text;
    out = RunCoral("bench-model --preset lite --input-dataset " + Dataset() +
                   " --input-frame 100000");
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("frame 100000"), std::string::npos) << out.text;
    out = RunCoral("bench-model --preset lite --input-run 00");
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--input-dataset"), std::string::npos) << out.text;
}

TEST_F(MapEvalCommands, BadOptionsFailClearly) {
    Output out = RunCoral("eval --descriptor ele-only --model " + Model() + " --dataset " +
                          Dataset() + " --json " + File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("variant"), std::string::npos) << out.text;
    // The flags of this round: a precision or index kind the build does not know is named.
    out = RunCoral("eval --precision int4 --model " + Model() + " --dataset " + Dataset() +
                   " --json " + File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--precision"), std::string::npos) << out.text;
    out = RunCoral("eval --verify-k 2 --stop-after-verified -1 --model " + Model() + " --dataset " +
                   Dataset() + " --json " + File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--stop-after-verified"), std::string::npos) << out.text;
    out = RunCoral("bench-model --preset lite --precision fp16");
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--precision"), std::string::npos) << out.text;
    out = RunCoral("bench-model --preset lite --idle-ms 20000");
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--idle-ms"), std::string::npos) << out.text;
    out = RunCoral("bench-model --preset lite --convolutions mkl");
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--convolutions"), std::string::npos) << out.text;
    out = RunCoral("bench-model --preset lite --no-fold --convolutions libtorch");
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("no --no-fold"), std::string::npos) << out.text;
    out = RunCoral("build-map --index hnsw --model " + Model() + " --dataset " + Dataset() +
                   " --out " + File("bad-index.map"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--index"), std::string::npos) << out.text;
    EXPECT_FALSE(fs::exists(File("bad-index.map")));
    out = RunCoral("eval --dataset " + Dataset() + " --json " + File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--model"), std::string::npos) << out.text;
    out = RunCoral("eval --descriptor scancontext --calibrate --dataset " + Dataset() + " --json " +
                   File("x.json"));
    EXPECT_NE(out.rc, 0);
    out = RunCoral("eval --descriptor scancontext --dataset " + Dataset() + " --runs 00 --json " +
                   File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("two runs"), std::string::npos) << out.text;
    out = RunCoral("eval --protocol fancy --descriptor scancontext --dataset " + Dataset() +
                   " --json " + File("x.json"));
    EXPECT_NE(out.rc, 0);
    out = RunCoral("eval --half-turn --descriptor scancontext --dataset " + Dataset() + " --json " +
                   File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--half-turn"), std::string::npos) << out.text;
    // The untrained lite model's window lies ahead of the robot: nothing to turn.
    out = RunCoral("eval --half-turn --model " + Model() + " --dataset " + Dataset() + " --json " +
                   File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("robot-centred"), std::string::npos) << out.text;
    out = RunCoral("eval --verify-k 3 --descriptor scancontext --dataset " + Dataset() +
                   " --json " + File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--verify-k"), std::string::npos) << out.text;
    out = RunCoral("eval --verify-k 500 --model " + Model() + " --dataset " + Dataset() +
                   " --json " + File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--verify-k"), std::string::npos) << out.text;
    out = RunCoral("eval --verify-k 2 --verify-precision 2 --model " + Model() + " --dataset " +
                   Dataset() + " --json " + File("x.json"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--verify-precision"), std::string::npos) << out.text;
    out = RunCoral("sim --small --route spiral --out " + File("spiral"));
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--route must be loop or tour"), std::string::npos) << out.text;
}

}  // namespace

namespace {

TEST(PlotCommand, DrawsCsvColumnsAndNamesWhatIsWrong) {
    const fs::path dir = fs::temp_directory_path() / ("coral_plot_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string csv = (dir / "summary.csv").string(), png = (dir / "latency.png").string();
    std::ofstream(csv) << "robots,p50 ms,p99 ms\n1,40.0,73.5\n2,44.9,74.4\n4,77.2,147.4\n";
    Output out = RunCoral("plot --csv " + csv +
                          " --x robots --y 'p50 ms' --y 'p99 ms' --log2-x "
                          "--log-y --out " +
                          png);
    ASSERT_EQ(out.rc, 0) << out.text;
    EXPECT_TRUE(fs::exists(png));

    out = RunCoral("plot --csv " + csv + " --x robots --y 'p90 ms' --out " + png);
    EXPECT_EQ(out.rc, 2);
    EXPECT_NE(out.text.find("no column 'p90 ms'"), std::string::npos) << out.text;
    std::ofstream(csv) << "robots,p50 ms\n1,40.0\nmany,44.9\n";
    out = RunCoral("plot --csv " + csv + " --x robots --y 'p50 ms' --out " + png);
    EXPECT_EQ(out.rc, 2);
    EXPECT_NE(out.text.find("row 3: 'robots' is not a number"), std::string::npos) << out.text;
    fs::remove_all(dir);
}

}  // namespace
