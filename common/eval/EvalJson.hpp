#pragma once
// The JSON report of `coral eval` (field list: docs/eval.md).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/eval/OpenSet.hpp"
#include "common/eval/Protocol.hpp"

namespace coral {

nlohmann::json RecallJson(const RecallResult& r);
nlohmann::json ProtocolJson(const ProtocolResult& result, const std::vector<EvalRun>& runs);
nlohmann::json OpenSetJson(const OpenSetResult& open_set, size_t max_curve_points = 200);
nlohmann::json CalibrationJson(const Calibration& calibration);

}  // namespace coral
