// coral eval: recall of a descriptor on dataset runs (cross-run or kitti protocol), open-set
// precision-recall of the top-1 decision, optional calibration stored in the model file, and
// recall@N plots. Descriptors: the model's (coral / ele-only / vis-only) or Scan Context.
#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>

#include "common/core/ProgressBar.hpp"
#include "common/eval/ErrorHistogram.hpp"
#include "common/eval/EvalJson.hpp"
#include "common/eval/PoseEval.hpp"
#include "common/eval/RecallPlot.hpp"
#include "common/eval/RunDescriptors.hpp"
#include "tools/coral/Command.hpp"
#include "tools/coral/DatasetInputs.hpp"

namespace coral {
namespace {

struct EvalOptions {
    tools::DatasetArgs inputs;
    std::string json, plot;
    std::string protocol = "cross-run";
    std::string descriptor = "coral";
    double radius_m = 25.0;
    double kitti_database_s = 170.0;
    double target_precision = 0.99;
    bool calibrate = false;
    bool calibrate_verification = false;  // only the verification threshold
    bool half_turn = false;
    int verify_k = 0;  // > 0: register the top K of every query (pose report, re-ranking)
    int stop_after_verified = 1;      // as the server's verification.stop_after_verified
    double verify_precision = 0.995;  // verified precision the calibration aims at
};

// Top k of the union of two result lists for one query (a place in both keeps its smaller
// distance): the query matched as driven and turned by 180 degrees.
std::vector<Match> MergeBest(std::vector<Match> a, const std::vector<Match>& b, size_t k) {
    std::map<int, float> best;
    for (const Match& m : a) best[m.place] = m.distance;
    for (const Match& m : b) {
        auto it = best.find(m.place);
        if (it == best.end() || m.distance < it->second) best[m.place] = m.distance;
    }
    a.clear();
    for (const auto& [place, distance] : best) a.push_back({place, distance});
    std::sort(a.begin(), a.end(), [](const Match& x, const Match& y) {
        return x.distance < y.distance || (x.distance == y.distance && x.place < y.place);
    });
    if (a.size() > k) a.resize(k);
    return a;
}

int Fail(const Status& s) {
    std::cerr << "error: " << s.ToString() << "\n";
    return 2;
}

// Checks that the model file holds the variant --descriptor asks for.
Status CheckVariant(const std::string& descriptor, const ModelInfo& info) {
    const bool single = info.variant == "ele-only" || info.variant == "vis-only";
    if (descriptor == "coral" && single)
        return Status::BadInput("--descriptor coral needs a fused model; this file holds the " +
                                info.variant + " variant (use --descriptor " + info.variant + ")");
    if (descriptor != "coral" && info.variant != descriptor)
        return Status::BadInput(
            "--descriptor " + descriptor + " needs a model trained with variant " + descriptor +
            " (coral train ... variant: " + descriptor + "); this file holds " + info.variant);
    return Status::Ok();
}

int RunEval(const EvalOptions& o) {
    const bool learned = o.descriptor != "scancontext";
    if (learned && o.inputs.model.empty())
        return Fail(Status::BadInput("--descriptor " + o.descriptor + " needs --model"));
    if (o.half_turn && !learned)
        return Fail(Status::BadInput("--half-turn applies to learned descriptors"));
    if (o.verify_k > 0 && !learned)
        return Fail(Status::BadInput(
            "--verify-k registers elevation images, which the scancontext path does not build"));
    if ((o.calibrate || o.calibrate_verification) && !learned)
        return Fail(Status::BadInput(
            "--calibrate stores the threshold in a model file; scancontext has none"));
    if (o.calibrate_verification && o.verify_k == 0)
        return Fail(Status::BadInput("--calibrate-verification needs --verify-k K (K >= 1)"));
    tools::DatasetArgs args = o.inputs;
    if (!learned) args.model.clear();  // Scan Context ignores a model
    auto in = tools::OpenDatasetInputs(args);
    if (!in.ok()) return Fail(in.status());
    const std::shared_ptr<DescriptorModel> model = in->model;
    if (learned)
        if (Status s = CheckVariant(o.descriptor, model->info()); !s.ok()) return Fail(s);
    if (o.half_turn && model->info().elevation_forward)
        return Fail(
            Status::BadInput("--half-turn needs a model with a robot-centred elevation window; " +
                             o.inputs.model + " looks ahead of the robot (elevation_forward)"));
    if (o.half_turn && model->info().structural_turns % 2 == 0)
        return Fail(Status::BadInput("--half-turn would describe every query twice for nothing: " +
                                     o.inputs.model + " pools over half turns (structural_turns " +
                                     std::to_string(model->info().structural_turns) + ")"));
    const std::vector<RunInfo>& runs = in->runs;
    if (o.protocol == "cross-run" && runs.size() < 2)
        return Fail(Status::BadInput(
            "the cross-run protocol needs at least two runs (use --protocol kitti)"));
    DescribeOptions d = in->describe;
    d.half_turn = o.half_turn;
    const Dataset& dataset = *in->dataset;
    const ScanContextConfig sc_config;
    std::vector<EvalRun> eval_runs;
    std::vector<EvalItem> items;
    std::vector<Descriptor> descriptors, turned;
    std::vector<ElevationImage> elevations;  // per item, for --verify-k
    std::vector<Eigen::Isometry3d> poses;
    std::vector<ScanContext> scan_contexts;
    DescribeTiming timing;
    double sc_ms = 0;
    for (size_t r = 0; r < runs.size(); ++r) {
        const RunInfo& run = runs[r];
        eval_runs.push_back({run.name, run.condition, run.direction});
        ProgressBar bar("eval " + o.descriptor + " " + run.name + " (" + run.condition + ")",
                        run.num_frames, "frames");
        const FrameProgress progress = [&bar](int done) { bar.Set(done); };
        std::vector<std::pair<int, std::pair<TimestampNs, Eigen::Isometry3d>>> frames;
        if (learned) {
            DescribeTiming t;
            auto described = DescribeRun(dataset, run, *model, d, progress, &t);
            if (!described.ok()) return Fail(described.status());
            for (auto& f : *described) {
                frames.push_back({f.frame, {f.stamp, f.T_world_lidar}});
                descriptors.push_back(std::move(f.descriptor));
                turned.push_back(std::move(f.turned));
                if (o.verify_k > 0) elevations.push_back(std::move(f.geometry));
                poses.push_back(f.T_world_lidar);
            }
            timing.embed_ms += t.embed_ms;
            timing.observation_ms += t.observation_ms;
            timing.descriptors += t.descriptors;
        } else {
            double ms = 0;
            auto described = ScanContextRun(dataset, run, sc_config, d.selection, progress, &ms);
            if (!described.ok()) return Fail(described.status());
            for (auto& f : *described) {
                frames.push_back({f.frame, {f.stamp, f.T_world_lidar}});
                scan_contexts.push_back(std::move(f.scan_context));
            }
            sc_ms += ms * described->size();
            timing.descriptors += static_cast<int>(described->size());
        }
        bar.Finish(std::to_string(frames.size()) + " places");
        const TimestampNs t0 = frames.empty() ? 0 : frames.front().second.first;
        for (const auto& [frame, pose] : frames)
            items.push_back({static_cast<int>(r), frame, pose.second.translation().head<2>(),
                             1e-9 * static_cast<double>(pose.first - t0),
                             pose.second.linear().col(0).head<2>().normalized()});
    }

    // Exact search for learned descriptors (evaluation must not depend on FLANN's approximation).
    const RankFn rank = [&](const std::vector<int>& db, const std::vector<int>& queries, int k) {
        std::vector<std::vector<Match>> out;
        if (learned) {
            std::vector<Descriptor> db_d, q_d;
            for (int i : db) db_d.push_back(descriptors[i]);
            for (int i : queries) q_d.push_back(descriptors[i]);
            IndexConfig ic;
            ic.kind = "linear";
            PlaceIndex index(ic);
            if (Status s = index.Build(db_d, static_cast<int>(db_d.front().size())); !s.ok())
                return out;
            out = index.QueryBatch(q_d, k);
            if (o.half_turn) {
                std::vector<Descriptor> q_t;
                for (int i : queries) q_t.push_back(turned[i]);
                const auto out_t = index.QueryBatch(q_t, k);
                for (size_t q = 0; q < out.size(); ++q)
                    out[q] = MergeBest(std::move(out[q]), out_t[q], static_cast<size_t>(k));
            }
            return out;
        }
        std::vector<ScanContext> db_sc;
        for (int i : db) db_sc.push_back(scan_contexts[i]);
        ScanContextDatabase database(sc_config);
        database.Build(std::move(db_sc));
        for (int i : queries) out.push_back(database.Query(scan_contexts[i], k));
        return out;
    };
    ProtocolConfig pc;
    pc.recall.positive_radius_m = o.radius_m;
    pc.kitti_database_s = o.kitti_database_s;
    const ProtocolResult result = o.protocol == "kitti"
                                      ? EvaluateKitti(eval_runs, items, rank, pc)
                                      : EvaluateCrossRun(eval_runs, items, rank, pc);
    if (result.pairs.empty() || result.overall.num_queries == 0)
        return Fail(Status::BadInput("no query has a database place within " +
                                     std::to_string(o.radius_m) +
                                     " m (check --runs, --protocol and --radius-m)"));

    nlohmann::json j = ProtocolJson(result, eval_runs);
    std::optional<VerificationCalibration> verify_cal;
    std::vector<ErrorSeries> pose_errors;  // for --plot
    if (o.verify_k > 0) {
        PoseEvalConfig pe;
        pe.verify_k = o.verify_k;
        pe.positive_radius_m = o.radius_m;
        // As the server decides: the model's calibrated threshold; a calibration measures all.
        const bool calibrating = o.calibrate || o.calibrate_verification;
        pe.stop_after_verified = calibrating ? 0 : o.stop_after_verified;
        pe.verification.min_score = calibrating ? 0.0 : model->info().verify_min_score;
        PoseEvaluator evaluator(items, elevations, poses, pe);
        const RankFn reranked = evaluator.Wrap(rank);
        const ProtocolResult after = o.protocol == "kitti"
                                         ? EvaluateKitti(eval_runs, items, reranked, pc)
                                         : EvaluateCrossRun(eval_runs, items, reranked, pc);
        nlohmann::json pj = evaluator.Json();
        pj["recall_at_1"] = result.overall.recall_at_1();
        pj["recall_at_1_reranked"] = after.overall.recall_at_1();
        for (const auto& [name, r] : after.per_revisit_direction) {
            pj["per_direction"][name]["recall_at_1_reranked"] = r.recall_at_1();
            pj["per_direction"][name]["recall_at_1"] =
                result.per_revisit_direction.at(name).recall_at_1();
        }
        const std::vector<PoseOutcome> outcomes = evaluator.outcomes();
        verify_cal = CalibrateVerification(outcomes, pe.verification, o.verify_precision);
        pj["min_score"] = pe.verification.min_score;
        pj["calibration"] = VerificationCalibrationJson(*verify_cal);
        pj["calibration"]["target_precision"] = o.verify_precision;
        j["pose"] = pj;
        std::map<std::string, ErrorSeries> by_direction;
        for (const PoseOutcome& po : outcomes) {
            if (!po.true_place || !po.registered) continue;
            ErrorSeries& s = by_direction[po.direction];
            s.translation.push_back(po.translation_error_m);
            s.yaw.push_back(po.yaw_error_deg);
        }
        for (auto& [name, s] : by_direction) {
            s.label = (name == "same"      ? "same way"
                       : name == "reverse" ? "reversed"
                                           : name) +
                      std::string(" (") + std::to_string(s.translation.size()) + ")";
            pose_errors.push_back(std::move(s));
        }
        const PoseSummary all = SummarisePoses(outcomes);
        std::printf(
            "pose (top %d registered, %.2f ms each): recall@1 %.4f -> %.4f re-ranked; true top-1 "
            "%d: translation error median %.3f m, p95 %.3f m; yaw error median %.3f deg, p95 "
            "%.3f deg; success %.4f; verified %d, precision %.4f, recall %.4f\n",
            o.verify_k, evaluator.ms_per_verification(), result.overall.recall_at_1(),
            after.overall.recall_at_1(), all.true_top1, all.translation_median_m,
            all.translation_p95_m, all.yaw_median_deg, all.yaw_p95_deg, all.success_rate,
            all.verified, all.verified_precision, all.verified_recall);
        for (const auto& [name, v] : pj["per_direction"].items())
            std::printf("  %-8s %s\n", name.c_str(), v.dump().c_str());
    }
    j["descriptor"] = o.descriptor;
    j["dataset"] = o.inputs.dataset;
    j["model"] = o.inputs.model;
    j["model_fingerprint"] = learned ? model->info().fingerprint : "";
    j["model_variant"] = learned ? model->info().variant : "";
    j["model_precision"] = learned ? model->info().precision : "";
    j["half_turn"] = o.half_turn;
    j["positive_radius_m"] = o.radius_m;
    j["every_m"] = o.inputs.every_m;
    j["num_descriptors"] = timing.descriptors;
    j["ms_per_descriptor"] =
        timing.descriptors > 0 ? (learned ? timing.embed_ms : sc_ms) / timing.descriptors : 0.0;
    if (learned)
        j["ms_per_observation"] =
            timing.descriptors > 0 ? timing.observation_ms / timing.descriptors : 0.0;
    const OpenSetResult open_set = ComputeOpenSet(result.open_set, o.target_precision);
    j["open_set"] = OpenSetJson(open_set);
    for (const auto& [direction, samples] : result.open_set_per_direction)
        j["open_set_per_direction"][direction] =
            OpenSetJson(ComputeOpenSet(samples, o.target_precision));
    if (learned) {
        const Calibration cal = Calibrate(result.open_set, o.target_precision);
        j["calibration"] = CalibrationJson(cal);
        if (o.calibrate || o.calibrate_verification) {
            if (o.calibrate && !cal.valid)
                return Fail(
                    Status::BadInput("calibration failed: no threshold gives any correct match"));
            // Without --verify-k the model keeps the verification threshold it has, with
            // --calibrate-verification its descriptor calibration.
            const ModelInfo& had = model->info();
            if (had.precision != "fp32")
                std::fprintf(stderr,
                             "note: calibrating from %s descriptors (cosine %.6f with fp32 on the "
                             "check batch); the model file keeps one calibration, used at every "
                             "precision\n",
                             had.precision.c_str(), had.precision_cosine);
            const double min_score = verify_cal ? verify_cal->min_score : had.verify_min_score;
            const bool descriptor = o.calibrate;
            if (Status s = WriteModelCalibration(
                    o.inputs.model, descriptor ? cal.accept_distance : had.accept_distance,
                    descriptor ? cal.confidence_scale : had.confidence_scale,
                    descriptor ? cal.confidence_centre : had.confidence_centre, min_score);
                !s.ok())
                return Fail(s);
            if (descriptor) j["calibration"]["written_to"] = o.inputs.model;
            if (verify_cal) {
                j["pose"]["calibration"]["written_to"] = o.inputs.model;
                std::printf(
                    "verification calibrated: min_score %.4f (verified precision %.4f, "
                    "recall %.4f, %s target %.3f)\n",
                    verify_cal->min_score, verify_cal->precision, verify_cal->recall,
                    verify_cal->reached_target ? "reached" : "max F1, missed", o.verify_precision);
            }
        }
    }
    {
        std::ofstream out(o.json);
        if (!out) return Fail(Status::BadInput("cannot write " + o.json));
        out << j.dump(2) << "\n";
    }
    if (!o.plot.empty()) {
        std::vector<RecallCurve> curves = {{"all pairs", result.overall.recall_at_n, false}};
        for (const auto& [name, r] : result.per_direction)
            if (result.per_direction.size() > 1)
                curves.push_back({name + " direction", r.recall_at_n, true});
        for (const auto& [name, r] : result.per_condition)
            if (result.per_condition.size() > 1)
                curves.push_back({"query " + name, r.recall_at_n, false});
        PlotConfig plot;
        plot.title = o.descriptor + ", " + result.protocol + " protocol (" +
                     std::to_string(result.pairs.size()) + " run pairs, " +
                     std::to_string(result.overall.num_queries) + " queries)";
        if (Status s = PlotRecallCurves(curves, plot, o.plot); !s.ok()) return Fail(s);
        if (!pose_errors.empty()) {
            ErrorHistogramConfig hist;
            hist.title = "Relative-pose errors of true top-1 matches (" + result.protocol +
                         ", top " + std::to_string(o.verify_k) + " registered)";
            const std::string path = PosePlotPath(o.plot);
            if (Status s = PlotErrorHistograms(pose_errors, hist, path); !s.ok()) return Fail(s);
        }
    }
    std::printf(
        "%s %s: recall@1 %.4f, recall@1%% %.4f (N=%d), %d queries over %zu pairs, db %d; "
        "max F1 %.3f; %.2f ms/descriptor\n",
        o.descriptor.c_str(), result.protocol.c_str(), result.overall.recall_at_1(),
        result.overall.recall_at_1pct, result.overall.one_percent_n, result.overall.num_queries,
        result.pairs.size(), result.overall.db_size, open_set.max_f1,
        j["ms_per_descriptor"].get<double>());
    for (const auto& [name, r] : result.per_direction)
        std::printf("  %-8s direction: recall@1 %.4f, recall@1%% %.4f\n", name.c_str(),
                    r.recall_at_1(), r.recall_at_1pct);
    for (const auto& [name, r] : result.per_revisit_direction) {
        const OpenSetResult os =
            ComputeOpenSet(result.open_set_per_direction.at(name), o.target_precision);
        std::printf(
            "  %-8s revisits: recall@1 %.4f, recall@1%% %.4f, max F1 %.3f, recall at %.0f%% "
            "precision %s\n",
            name.c_str(), r.recall_at_1(), r.recall_at_1pct, os.max_f1, 100.0 * o.target_precision,
            os.reaches_target ? std::to_string(os.recall_at_target).c_str() : "not reached");
    }
    for (const auto& [name, r] : result.per_condition)
        std::printf("  query %-10s recall@1 %.4f, recall@1%% %.4f\n", name.c_str(), r.recall_at_1(),
                    r.recall_at_1pct);
    std::printf("report: %s%s%s\n", o.json.c_str(),
                o.plot.empty() ? "" : ", plot: ", o.plot.c_str());
    return 0;
}

tools::Registration reg{
    "eval", [](CLI::App& app, int& exit_code) {
        auto o = std::make_shared<EvalOptions>();
        auto* sub = app.add_subcommand(
            "eval",
            "Recall@N of a descriptor on dataset runs (docs/eval.md). cross-run: every ordered "
            "pair of "
            "different runs, one as database, the other as queries; kitti: per run, the first 170 "
            "s are "
            "the database. A query is a hit when a retrieved place lies within --radius-m");
        tools::AddDatasetOptions(sub, o->inputs, /*model_required=*/false, "Evaluate");
        sub->add_option("--protocol", o->protocol, "cross-run or kitti")
            ->capture_default_str()
            ->check(CLI::IsMember({"cross-run", "kitti"}));
        sub->add_option(
               "--descriptor", o->descriptor,
               "coral (the model's fused descriptor), ele-only / vis-only (a model of that "
               "variant), scancontext (training-free, needs no model)")
            ->capture_default_str()
            ->check(CLI::IsMember({"coral", "ele-only", "vis-only", "scancontext"}));
        sub->add_option("--json", o->json, "Report to write")->required();
        sub->add_option("--plot", o->plot,
                        "Also draw recall@N curves to this PNG (with --verify-k also the "
                        "pose-error histograms to its name with -pose before .png)");
        sub->add_flag("--half-turn", o->half_turn,
                      "Also match each query turned by 180 degrees (robot-centred windows; "
                      "twice the network time per query): revisits driven the other way");
        sub->add_option("--verify-k", o->verify_k,
                        "Register each query against its top K candidates: relative-pose errors, "
                        "verified precision / recall and recall@1 after re-ranking (the JSON's "
                        "pose object, docs/eval.md); 0 = off")
            ->capture_default_str()
            ->check(CLI::Range(0, 100));
        sub->add_option("--stop-after-verified", o->stop_after_verified,
                        "With --verify-k: stop registering a query's candidates once this many are "
                        "verified, as the server's verification.stop_after_verified (0 = all K; "
                        "a calibration always registers all K)")
            ->capture_default_str()
            ->check(CLI::Range(0, 100));
        sub->add_flag("--calibrate", o->calibrate,
                      "Store the distance at --target-precision and the confidence logistic in the "
                      "model file; with --verify-k also the verification threshold at "
                      "--verify-precision");
        sub->add_flag("--calibrate-verification", o->calibrate_verification,
                      "Store only the verification threshold (needs --verify-k); the model's "
                      "descriptor calibration stays");
        sub->add_option("--verify-precision", o->verify_precision,
                        "Verified precision the verification calibration aims at")
            ->capture_default_str()
            ->check(CLI::Range(0.5, 1.0));
        sub->add_option("--target-precision", o->target_precision,
                        "Precision of the accept threshold")
            ->capture_default_str()
            ->check(CLI::Range(0.5, 1.0));
        sub->add_option("--radius-m", o->radius_m,
                        "A retrieved place within this distance is a hit")
            ->capture_default_str()
            ->check(CLI::Range(0.1, 1000.0));
        sub->add_option("--kitti-database-s", o->kitti_database_s,
                        "kitti protocol: seconds of each run in the database")
            ->capture_default_str()
            ->check(CLI::Range(1.0, 1e6));
        sub->callback([o, &exit_code] { exit_code = RunEval(*o); });
    }};

}  // namespace
}  // namespace coral
