// Registration benchmark (issue 14): milliseconds per verification of one candidate (the stored
// geometry decoded, the place's fields, coarse yaw + x/y, refinement and signals) on one core,
// split by stage, and the errors, on simulated LiDAR observations of the test street
// (tests/unit/SyntheticStreet.hpp) driven both ways. Usage: bench_registration [repeats=50]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "common/elevation/ObservationBuilder.hpp"
#include "common/net/SgemmRate.hpp"
#include "common/registration/PlaceGeometry.hpp"
#include "common/registration/Registration.hpp"
#include "common/registration/Verification.hpp"
#include "tests/unit/SyntheticStreet.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

double Median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

coral::ElevationImage Observe(const coral::testing::Scene& scene, const Eigen::Isometry3d& T,
                              std::mt19937& rng) {
    coral::testing::LidarModel lidar;
    coral::ObservationConfig cfg;
    cfg.image.rows = cfg.image.cols = 80;
    cfg.image.cell_size_m = 1.0;
    cfg.image.forward = false;
    cfg.map.size_cells = cfg.MapCellsForWindow();
    coral::ObservationBuilder b{cfg};
    (void)b.AddScan(coral::testing::ScanScene(scene, T, lidar, rng).cloud, T, 1);
    return b.Build()->geometry;  // sampled for registration, as maps store it
}

}  // namespace

int main(int argc, char** argv) {
    // The machine's reference rate, so that the figures below are also ratios (bench/README.md).
    std::printf("%s\n", coral::net::SgemmLine(coral::net::MeasureSgemm(1)).c_str());
    const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 50;
    const coral::testing::Scene street = coral::testing::MakeStreet();
    std::mt19937 rng(3);
    const Eigen::Isometry3d place_pose = coral::testing::StreetPose(street, 40, 0.5, 0.0);
    const coral::ElevationImage place = Observe(street, place_pose, rng);
    struct Case {
        const char* name;
        Eigen::Isometry3d pose;
    };
    const std::vector<Case> cases = {
        {"same way, 3 m ahead", coral::testing::StreetPose(street, 43, -0.8, 0.07)},
        {"reversed, 2 m behind", coral::testing::StreetPose(street, 38, -1.5, M_PI - 0.05)},
        {"same way, 9 m ahead", coral::testing::StreetPose(street, 49, 1.0, -0.03)},
    };
    const coral::RegistrationOptions options;
    std::printf(
        "registration of an 80 x 80 window at 1 m, %d repeats per case, one thread; per query "
        "once: the query's fields; per candidate: the stored PNG decoded, the place's fields, "
        "coarse and refined registration (= one verification)\n",
        repeats);
    const std::vector<uint8_t> png = *coral::EncodePlaceGeometry(place);
    const coral::GeometryWindow window = coral::WindowOf(place.config);
    std::vector<double> all_total;
    for (const Case& c : cases) {
        const coral::ElevationImage query = Observe(street, c.pose, rng);
        std::vector<double> query_ms, decode_ms, fields_ms, coarse_ms, refine_ms, total_ms;
        coral::RegistrationResult last;
        for (int i = 0; i < repeats; ++i) {
            const auto t0 = Clock::now();
            const coral::QueryFields q(query, options);
            const auto t1 = Clock::now();
            const coral::ElevationImage stored =
                *coral::DecodePlaceGeometry(png, window, place_pose);
            const auto t2 = Clock::now();
            const coral::PlaceFields fields(stored, options);
            const auto t3 = Clock::now();
            last = *coral::RegisterElevation(fields, q, options);
            const auto t4 = Clock::now();
            const auto cands = coral::CoarseRegister(fields.view, q.view, options.coarse);
            const auto t5 = Clock::now();
            coral::RefinePose(fields.coarse, fields.fine, q.cells, cands.front().pose,
                              options.refine);
            const auto t6 = Clock::now();
            query_ms.push_back(Ms(t0, t1));
            decode_ms.push_back(Ms(t1, t2));
            fields_ms.push_back(Ms(t2, t3));
            coarse_ms.push_back(Ms(t4, t5));
            refine_ms.push_back(Ms(t5, t6));
            total_ms.push_back(Ms(t1, t4));
            all_total.push_back(total_ms.back());
        }
        const Eigen::Isometry3d truth = place_pose.inverse() * c.pose;
        const double t_err = (last.T_place_query.translation() - truth.translation()).norm();
        const Eigen::Matrix3d dR = last.T_place_query.linear().transpose() * truth.linear();
        const double yaw_err = std::abs(coral::YawOf(dR)) * 180.0 / M_PI;
        std::printf(
            "%-22s median ms: query fields %.3f | decode %.3f, place fields %.3f, coarse %.3f, "
            "one refinement %.3f, verification %.3f | error %.3f m, %.3f deg | overlap %.2f, "
            "inliers %.2f, conditioning %.3f, verified %s\n",
            c.name, Median(query_ms), Median(decode_ms), Median(fields_ms), Median(coarse_ms),
            Median(refine_ms), Median(total_ms), t_err, yaw_err, last.refine.overlap,
            last.refine.inlier_share, last.refine.translation_conditioning,
            coral::Verified(last, coral::VerificationConfig{}) ? "yes" : "no");
    }
    std::printf("median ms per verification (one candidate) over all cases: %.3f\n",
                Median(all_total));
    return 0;
}
