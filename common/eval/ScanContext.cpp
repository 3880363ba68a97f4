#include "common/eval/ScanContext.hpp"

#include <algorithm>
#include <cmath>

#include "common/map/Flann.hpp"

namespace coral {

ScanContext MakeScanContext(const LidarCloud& cloud, const ScanContextConfig& config) {
    ScanContext sc;
    constexpr float kEmpty = -1000.f;
    sc.grid = Eigen::MatrixXf::Constant(config.rings, config.sectors, kEmpty);
    const double ring_m = config.max_range_m / config.rings;
    const double sector_rad = 2.0 * M_PI / config.sectors;
    for (const LidarPoint& p : cloud) {
        const double range = std::hypot(p.x, p.y);
        if (range >= config.max_range_m || range <= 1e-6) continue;
        double yaw = std::atan2(p.y, p.x);
        if (yaw < 0) yaw += 2.0 * M_PI;
        const int ring = std::min(config.rings - 1, static_cast<int>(range / ring_m));
        const int sector = std::min(config.sectors - 1, static_cast<int>(yaw / sector_rad));
        float& cell = sc.grid(ring, sector);
        cell = std::max(cell, static_cast<float>(p.z + config.lidar_height_m));
    }
    // Empty bins and bins below the assumed ground hold 0.
    sc.grid = sc.grid.cwiseMax(0.f);
    sc.ring_key = sc.grid.rowwise().mean();
    return sc;
}

double ScanContextDistance(const ScanContext& a, const ScanContext& b, int* best_shift) {
    const int sectors = static_cast<int>(a.grid.cols());
    const Eigen::RowVectorXf na = a.grid.colwise().norm(), nb = b.grid.colwise().norm();
    // dots(i, j) = column i of a . column j of b, for all pairs at once.
    const Eigen::MatrixXf dots = a.grid.transpose() * b.grid;
    double best = 1.0;
    int arg = 0;
    for (int shift = 0; shift < sectors; ++shift) {
        double sum = 0;
        int used = 0;
        for (int i = 0; i < sectors; ++i) {
            const int j = (i + shift) % sectors;
            if (na[i] <= 0.f || nb[j] <= 0.f) continue;
            sum += 1.0 - dots(i, j) / (double(na[i]) * nb[j]);
            ++used;
        }
        const double d = used > 0 ? sum / used : 1.0;
        if (d < best) {
            best = d;
            arg = shift;
        }
    }
    if (best_shift) *best_shift = arg;
    return best;
}

struct ScanContextDatabase::Impl {
    ScanContextConfig config;
    std::vector<ScanContext> scans;
    std::vector<float> keys;  // scans x rings
    std::unique_ptr<flann::KDTreeSingleIndex<flann::L2<float>>> tree;
};

ScanContextDatabase::ScanContextDatabase(const ScanContextConfig& config)
    : impl_(std::make_unique<Impl>()) {
    impl_->config = config;
}
ScanContextDatabase::~ScanContextDatabase() = default;
ScanContextDatabase::ScanContextDatabase(ScanContextDatabase&&) noexcept = default;
ScanContextDatabase& ScanContextDatabase::operator=(ScanContextDatabase&&) noexcept = default;

void ScanContextDatabase::Build(std::vector<ScanContext> scans) {
    Impl& m = *impl_;
    m.tree.reset();
    m.scans = std::move(scans);
    const int rings = m.config.rings;
    m.keys.assign(m.scans.size() * rings, 0.f);
    for (size_t i = 0; i < m.scans.size(); ++i)
        std::copy(m.scans[i].ring_key.data(), m.scans[i].ring_key.data() + rings,
                  m.keys.begin() + i * rings);
    if (m.scans.empty()) return;
    flann::Matrix<float> data(m.keys.data(), m.scans.size(), rings);
    m.tree = std::make_unique<flann::KDTreeSingleIndex<flann::L2<float>>>(
        data, flann::KDTreeSingleIndexParams(10));
    m.tree->buildIndex();
}

std::vector<Match> ScanContextDatabase::Query(const ScanContext& query, int k) const {
    const Impl& m = *impl_;
    if (!m.tree || k <= 0 || query.ring_key.size() != m.config.rings) return {};
    const int n =
        static_cast<int>(std::min<size_t>(std::max(m.config.num_candidates, k), m.scans.size()));
    std::vector<size_t> idx(n);
    std::vector<float> d2(n);
    Eigen::VectorXf key = query.ring_key;
    flann::Matrix<float> q(key.data(), 1, m.config.rings);
    flann::Matrix<size_t> im(idx.data(), 1, n);
    flann::Matrix<float> dm(d2.data(), 1, n);
    m.tree->knnSearch(q, im, dm, n, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED));
    std::vector<Match> out;
    for (int i = 0; i < n; ++i) {
        if (idx[i] >= m.scans.size()) continue;
        out.push_back({static_cast<int>(idx[i]),
                       static_cast<float>(ScanContextDistance(query, m.scans[idx[i]]))});
    }
    std::sort(out.begin(), out.end(), [](const Match& a, const Match& b) {
        return a.distance < b.distance || (a.distance == b.distance && a.place < b.place);
    });
    if (static_cast<int>(out.size()) > k) out.resize(k);
    return out;
}

size_t ScanContextDatabase::size() const { return impl_->scans.size(); }

}  // namespace coral
