#include "common/eval/EvalJson.hpp"

namespace coral {

nlohmann::json RecallJson(const RecallResult& r) {
    return {{"recall_at_1", r.recall_at_1()},
            {"recall_at_1pct", r.recall_at_1pct},
            {"recall_at_n", r.recall_at_n},
            {"one_percent_n", r.one_percent_n},
            {"num_queries", r.num_queries},
            {"num_skipped", r.num_skipped},
            {"db_size", r.db_size}};
}

nlohmann::json ProtocolJson(const ProtocolResult& result, const std::vector<EvalRun>& runs) {
    nlohmann::json j = RecallJson(result.overall);
    j["protocol"] = result.protocol;
    j["num_pairs"] = result.pairs.size();
    for (const auto& [name, r] : result.per_condition) j["per_condition"][name] = RecallJson(r);
    for (const auto& [name, r] : result.per_direction) j["per_direction"][name] = RecallJson(r);
    for (const auto& [name, r] : result.per_revisit_direction)
        j["per_revisit_direction"][name] = RecallJson(r);
    j["pairs"] = nlohmann::json::array();
    for (const PairRecall& p : result.pairs) {
        nlohmann::json pj = RecallJson(p.recall);
        pj.erase("recall_at_n");
        pj["db_run"] = runs[p.db_run].name;
        pj["query_run"] = runs[p.query_run].name;
        pj["db_condition"] = runs[p.db_run].condition;
        pj["query_condition"] = runs[p.query_run].condition;
        pj["direction"] =
            runs[p.db_run].direction == runs[p.query_run].direction ? "same" : "reverse";
        j["pairs"].push_back(pj);
    }
    return j;
}

nlohmann::json OpenSetJson(const OpenSetResult& o, size_t max_curve_points) {
    nlohmann::json curve = nlohmann::json::array();
    for (const PrPoint& p : Decimate(o.curve, max_curve_points))
        curve.push_back(
            {{"threshold", p.threshold}, {"precision", p.precision}, {"recall", p.recall}});
    nlohmann::json j = {{"num_queries", o.num_queries},
                        {"num_with_true_place", o.num_with_positive},
                        {"max_f1", o.max_f1},
                        {"max_f1_threshold", o.max_f1_threshold},
                        {"target_precision", o.target_precision},
                        {"reaches_target_precision", o.reaches_target},
                        {"pr_curve", curve}};
    // null when no threshold reaches the target precision.
    j["distance_at_target_precision"] =
        o.reaches_target ? nlohmann::json(o.distance_at_target) : nlohmann::json(nullptr);
    j["recall_at_target_precision"] =
        o.reaches_target ? nlohmann::json(o.recall_at_target) : nlohmann::json(nullptr);
    return j;
}

nlohmann::json CalibrationJson(const Calibration& c) {
    return {{"valid", c.valid},
            {"reached_target_precision", c.reached_target},
            {"accept_distance", c.accept_distance},
            {"confidence_scale", c.confidence_scale},
            {"confidence_centre", c.confidence_centre},
            {"precision_at_accept", c.precision_at_accept},
            {"recall_at_accept", c.recall_at_accept},
            {"confidence_formula",
             "1 / (1 + exp(-confidence_scale * (confidence_centre - distance)))"}};
}

}  // namespace coral
