#include "common/eval/PoseEval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

namespace coral {
namespace {

double Quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const double pos = q * (v.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(pos));
    const size_t j = std::min(i + 1, v.size() - 1);
    return v[i] + (pos - i) * (v[j] - v[i]);
}

}  // namespace

PoseSummary SummarisePoses(const std::vector<PoseOutcome>& outcomes) {
    PoseSummary s;
    std::vector<double> t, yaw, vt, vyaw, horizontal, vertical;
    int success = 0, verified_true = 0, with_true = 0;
    for (const PoseOutcome& o : outcomes) {
        ++s.queries;
        if (o.has_true_place) ++with_true;
        if (o.verified) {
            ++s.verified;
            if (o.true_place) ++verified_true;
        }
        if (!o.true_place) continue;
        ++s.true_top1;
        if (!o.registered) continue;
        t.push_back(o.translation_error_m);
        horizontal.push_back(o.horizontal_error_m);
        vertical.push_back(o.vertical_error_m);
        yaw.push_back(o.yaw_error_deg);
        if (o.verified) {
            vt.push_back(o.translation_error_m);
            vyaw.push_back(o.yaw_error_deg);
        }
        if (o.translation_error_m <= 2.0 && o.yaw_error_deg <= 5.0) ++success;
    }
    s.translation_median_m = Quantile(t, 0.5);
    s.translation_p95_m = Quantile(t, 0.95);
    s.horizontal_median_m = Quantile(horizontal, 0.5);
    s.horizontal_p95_m = Quantile(horizontal, 0.95);
    s.vertical_median_m = Quantile(vertical, 0.5);
    s.yaw_median_deg = Quantile(yaw, 0.5);
    s.yaw_p95_deg = Quantile(yaw, 0.95);
    s.success_rate = s.true_top1 > 0 ? static_cast<double>(success) / s.true_top1 : 0.0;
    s.verified_precision = s.verified > 0 ? static_cast<double>(verified_true) / s.verified : 0.0;
    s.verified_recall = with_true > 0 ? static_cast<double>(verified_true) / with_true : 0.0;
    s.verified_translation_median_m = Quantile(vt, 0.5);
    s.verified_translation_p95_m = Quantile(vt, 0.95);
    s.verified_yaw_median_deg = Quantile(vyaw, 0.5);
    s.verified_yaw_p95_deg = Quantile(vyaw, 0.95);
    return s;
}

VerificationCalibration CalibrateVerification(const std::vector<PoseOutcome>& outcomes,
                                              const VerificationConfig& base,
                                              double target_precision) {
    std::vector<std::pair<double, bool>> scored;  // (score, top-1 is a true place)
    int with_true = 0;
    for (const PoseOutcome& o : outcomes) {
        if (o.has_true_place) ++with_true;
        // Tier 1 or 2: every threshold of `base` but min_score holds.
        if (o.registered && RankTier(o.registration, base) >= 1)
            scored.emplace_back(RegistrationScore(o.registration), o.true_place);
    }
    std::sort(scored.begin(), scored.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    VerificationCalibration best, best_f1;
    double f1_max = -1.0;
    int correct = 0;
    for (size_t i = 0; i < scored.size(); ++i) {
        correct += scored[i].second ? 1 : 0;
        // Thresholds only between distinct scores: all matches at a score pass together.
        if (i + 1 < scored.size() && scored[i + 1].first == scored[i].first) continue;
        VerificationCalibration c;
        c.min_score = scored[i].first;
        c.verified = static_cast<int>(i + 1);
        c.precision = static_cast<double>(correct) / c.verified;
        c.recall = with_true > 0 ? static_cast<double>(correct) / with_true : 0.0;
        if (c.precision >= target_precision) {
            c.reached_target = true;
            best = c;  // the lowest threshold that keeps the precision
        }
        const double f1 =
            c.precision + c.recall > 0 ? 2 * c.precision * c.recall / (c.precision + c.recall) : 0;
        if (f1 > f1_max) {
            f1_max = f1;
            best_f1 = c;
        }
    }
    return best.reached_target ? best : best_f1;
}

nlohmann::json VerificationCalibrationJson(const VerificationCalibration& c) {
    return {{"min_score", c.min_score},
            {"reached_target_precision", c.reached_target},
            {"verified", c.verified},
            {"precision", c.precision},
            {"recall", c.recall}};
}

PoseEvaluator::PoseEvaluator(const std::vector<EvalItem>& items,
                             const std::vector<ElevationImage>& elevation,
                             const std::vector<Eigen::Isometry3d>& pose, PoseEvalConfig config)
    : items_(items), elevation_(elevation), pose_(pose), config_(std::move(config)) {}

const PoseEvaluator::Registered& PoseEvaluator::RegisterPair(
    int place, int query, std::unique_ptr<QueryFields>& query_fields) {
    const auto key = std::make_pair(place, query);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
    Registered out;
    const auto t0 = std::chrono::steady_clock::now();
    Result<RegistrationResult> r = Status::BadInput("not registrable");
    const ElevationImage& p = elevation_[place];
    const ElevationImage& q = elevation_[query];
    if (CheckRegistrable(p, "place").ok() && CheckRegistrable(q, "query").ok()) {
        // The query's side once for its candidates, as the server does.
        if (!query_fields) query_fields = std::make_unique<QueryFields>(q, config_.registration);
        r = RegisterElevation(PlaceFields(p, config_.registration), *query_fields,
                              config_.registration);
    }
    ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++registrations_;
    if (r.ok()) {
        out.reg = *r;
        out.tier = RankTier(out.reg, config_.verification);
        out.verified = out.tier == 2;
        out.score = RegistrationScore(out.reg);
    }
    return cache_.emplace(key, std::move(out)).first->second;
}

RankFn PoseEvaluator::Wrap(RankFn rank) {
    return [this, rank](const std::vector<int>& db, const std::vector<int>& queries, int k) {
        const int want = std::max(k, config_.verify_k);
        std::vector<std::vector<Match>> ranked = rank(db, queries, want);
        const double r2 = config_.positive_radius_m * config_.positive_radius_m;
        for (size_t qi = 0; qi < ranked.size() && qi < queries.size(); ++qi) {
            std::vector<Match>& cands = ranked[qi];
            const int q = queries[qi];
            struct Scored {
                Match match;
                const Registered* reg;
            };
            std::vector<Scored> top;
            const size_t n = std::min<size_t>(cands.size(), std::max(config_.verify_k, 0));
            std::unique_ptr<QueryFields> query_fields;
            int verified = 0;  // the unregistered rest keep their descriptor order after these
            for (size_t c = 0; c < n; ++c) {
                if (EnoughVerified(verified, config_.stop_after_verified)) break;
                top.push_back({cands[c], &RegisterPair(db[cands[c].place], q, query_fields)});
                if (top.back().reg->verified) ++verified;
            }
            // Verified, then plausible, each by score; then the rest in descriptor order.
            std::stable_sort(top.begin(), top.end(), [](const Scored& a, const Scored& b) {
                return RanksBefore(a.reg->tier, a.reg->score, b.reg->tier, b.reg->score);
            });
            for (size_t c = 0; c < top.size(); ++c) cands[c] = top[c].match;

            PoseOutcome o;
            const EvalItem& qi_item = items_[q];
            bool same_way = false;
            for (int d : db)
                if ((items_[d].xy - qi_item.xy).squaredNorm() <= r2) {
                    o.has_true_place = true;
                    if (items_[d].heading.dot(qi_item.heading) >= 0) same_way = true;
                }
            // As the protocol's per_revisit_direction: "same" when a true place heads within 90
            // degrees, "reverse" when all head the other way; "none" without a true place.
            o.direction = !o.has_true_place ? "none" : same_way ? "same" : "reverse";
            if (!top.empty()) {
                const RegistrationResult& best = top.front().reg->reg;
                const int p = db[top.front().match.place];
                o.true_place = (items_[p].xy - qi_item.xy).squaredNorm() <= r2;
                o.registered = best.ok;
                o.registration = best;
                o.distance = top.front().match.distance;
                o.verified = top.front().reg->verified;
                if (best.ok) {
                    const Eigen::Isometry3d truth = pose_[p].inverse() * pose_[q];
                    const Eigen::Vector3d e =
                        best.T_place_query.translation() - truth.translation();
                    o.translation_error_m = e.norm();
                    // Split along gravity: the error in the world frame's axes.
                    const Eigen::Vector3d e_world = pose_[p].linear() * e;
                    o.horizontal_error_m = e_world.head<2>().norm();
                    o.vertical_error_m = std::abs(e_world.z());
                    const Eigen::Matrix3d dR =
                        best.T_place_query.linear().transpose() * truth.linear();
                    o.yaw_error_deg = std::abs(YawOf(dR)) * 180.0 / M_PI;
                }
            }
            if (!db.empty() && outcomes_.insert_or_assign({db.front(), q}, o).second)
                candidates_registered_ += static_cast<long>(top.size());
            if (static_cast<int>(cands.size()) > k) cands.resize(k);
        }
        return ranked;
    };
}

std::vector<PoseOutcome> PoseEvaluator::outcomes() const {
    std::vector<PoseOutcome> out;
    for (const auto& [key, o] : outcomes_) out.push_back(o);
    return out;
}

nlohmann::json PoseSummaryJson(const PoseSummary& s) {
    nlohmann::json j;
    j["queries"] = s.queries;
    j["true_top1"] = s.true_top1;
    j["translation_error_m"] = {{"median", s.translation_median_m}, {"p95", s.translation_p95_m}};
    j["horizontal_error_m"] = {{"median", s.horizontal_median_m}, {"p95", s.horizontal_p95_m}};
    j["vertical_error_m"] = {{"median", s.vertical_median_m}};
    j["yaw_error_deg"] = {{"median", s.yaw_median_deg}, {"p95", s.yaw_p95_deg}};
    j["success_rate"] = s.success_rate;
    j["verified"] = s.verified;
    j["verified_precision"] = s.verified_precision;
    j["verified_recall"] = s.verified_recall;
    j["verified_translation_error_m"] = {{"median", s.verified_translation_median_m},
                                         {"p95", s.verified_translation_p95_m}};
    j["verified_yaw_error_deg"] = {{"median", s.verified_yaw_median_deg},
                                   {"p95", s.verified_yaw_p95_deg}};
    return j;
}

nlohmann::json PoseEvaluator::Json() const {
    const std::vector<PoseOutcome> all = outcomes();
    nlohmann::json j = PoseSummaryJson(SummarisePoses(all));
    std::map<std::string, std::vector<PoseOutcome>> by;
    for (const PoseOutcome& o : all) by[o.direction].push_back(o);
    for (const auto& [name, v] : by) j["per_direction"][name] = PoseSummaryJson(SummarisePoses(v));
    j["verify_k"] = config_.verify_k;
    j["stop_after_verified"] = config_.stop_after_verified;
    j["registrations_per_query"] =
        outcomes_.empty() ? 0.0 : static_cast<double>(candidates_registered_) / outcomes_.size();
    j["ms_per_verification"] = ms_per_verification();
    return j;
}

}  // namespace coral
