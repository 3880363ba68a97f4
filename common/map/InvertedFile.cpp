#include "common/map/InvertedFile.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "common/core/Bf16.hpp"

namespace coral {
namespace {

constexpr size_t kChunk = 4096;  // rows per matrix product when assigning to centres

template <typename T>
void Put(std::vector<char>& out, const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    out.insert(out.end(), p, p + sizeof(T));
}

// Reads what the serialized bytes hold, refusing to run past their end.
class Cursor {
  public:
    Cursor(const char* p, size_t size) : p_(p), left_(size) {}
    bool Read(void* out, size_t bytes) {
        if (bytes > left_) return false;
        std::memcpy(out, p_, bytes);
        p_ += bytes;
        left_ -= bytes;
        return true;
    }
    size_t left() const { return left_; }

  private:
    const char* p_;
    size_t left_;
};

uint16_t ToBf16(float f) {
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    if ((bits & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((bits >> 16) | 0x40);
    bits += 0x7fffu + ((bits >> 16) & 1u);  // round to nearest, ties to even
    return static_cast<uint16_t>(bits >> 16);
}

// x . q with x in bfloat16: a bfloat16 widened to float is its 16 bits under 16 zero bits, which
// SSE2 (every x86-64) does with one unpack per four values.
float DotBf16(const uint16_t* x, const float* q, int dim) {
    int j = 0;
    float sum = 0.f;
#if defined(__SSE2__)
    const __m128i zero = _mm_setzero_si128();
    __m128 acc[4] = {_mm_setzero_ps(), _mm_setzero_ps(), _mm_setzero_ps(), _mm_setzero_ps()};
    for (; j + 16 <= dim; j += 16) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(x + j));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(x + j + 8));
        acc[0] = _mm_add_ps(
            acc[0], _mm_mul_ps(_mm_castsi128_ps(_mm_unpacklo_epi16(zero, a)), _mm_loadu_ps(q + j)));
        acc[1] = _mm_add_ps(acc[1], _mm_mul_ps(_mm_castsi128_ps(_mm_unpackhi_epi16(zero, a)),
                                               _mm_loadu_ps(q + j + 4)));
        acc[2] = _mm_add_ps(acc[2], _mm_mul_ps(_mm_castsi128_ps(_mm_unpacklo_epi16(zero, b)),
                                               _mm_loadu_ps(q + j + 8)));
        acc[3] = _mm_add_ps(acc[3], _mm_mul_ps(_mm_castsi128_ps(_mm_unpackhi_epi16(zero, b)),
                                               _mm_loadu_ps(q + j + 12)));
    }
    float lanes[4];
    _mm_storeu_ps(lanes, _mm_add_ps(_mm_add_ps(acc[0], acc[1]), _mm_add_ps(acc[2], acc[3])));
    sum = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
#endif
    for (; j < dim; ++j) sum += Bf16ToFloat(x[j]) * q[j];
    return sum;
}

}  // namespace

void InvertedFile::SetCentres(RowMatrix centres) {
    centres_ = std::move(centres);
    centre_sq_norms_ = centres_.rowwise().squaredNorm();
}

std::vector<int> InvertedFile::Nearest(const float* rows, size_t count) const {
    std::vector<int> out(count, 0);
    for (size_t start = 0; start < count; start += kChunk) {
        const size_t m = std::min(kChunk, count - start);
        const Eigen::Map<const RowMatrix> x(rows + start * dim_, m, dim_);
        const RowMatrix dots = x * centres_.transpose();  // m x lists
        for (size_t i = 0; i < m; ++i) {
            // |x - c|^2 = |x|^2 - 2 x.c + |c|^2; |x|^2 is the same for every centre.
            const Eigen::RowVectorXf d = centre_sq_norms_.transpose() - 2.f * dots.row(i);
            Eigen::Index best = 0;
            d.minCoeff(&best);
            out[start + i] = static_cast<int>(best);
        }
    }
    return out;
}

InvertedFile::Cell& InvertedFile::Writable(int cell) {
    std::shared_ptr<Cell>& c = cells_[cell];
    // Another index holds it too (the map version still serving): this one gets its own copy.
    // A count that drops meanwhile only costs a copy that was not needed.
    if (c.use_count() > 1) c = std::make_shared<Cell>(*c);
    return *c;
}

void InvertedFile::ResetCells(size_t lists) {
    cells_.clear();
    cells_.reserve(lists);
    for (size_t i = 0; i < lists; ++i) cells_.push_back(std::make_shared<Cell>());
}

void InvertedFile::Reserve(int cell, size_t more) {
    if (more == 0) return;
    Cell& c = Writable(cell);
    c.ids.reserve(c.ids.size() + more);
    if (format_ == CellFormat::kBf16)
        c.bf16.reserve(c.bf16.size() + more * dim_);
    else
        c.vectors.reserve(c.vectors.size() + more * dim_);
    c.sq_norms.reserve(c.sq_norms.size() + more);
}

void InvertedFile::Append(int cell, int id, const float* row) {
    Cell& c = Writable(cell);
    c.ids.push_back(id);
    if (format_ == CellFormat::kBf16) {
        float sq = 0.f;
        for (int j = 0; j < dim_; ++j) {
            c.bf16.push_back(ToBf16(row[j]));
            const float v = Bf16ToFloat(c.bf16.back());
            sq += v * v;
        }
        c.sq_norms.push_back(sq);
        return;
    }
    c.vectors.insert(c.vectors.end(), row, row + dim_);
    c.sq_norms.push_back(Eigen::Map<const Eigen::VectorXf>(row, dim_).squaredNorm());
}

void InvertedFile::ScanCell(const Cell& cell, const float* query, float q2,
                            std::vector<InvertedFileHit>& hits) const {
    const size_t size = cell.ids.size();
    auto hit = [&](size_t i, float dot) {
        hits.push_back({cell.ids[i], std::max(0.f, cell.sq_norms[i] - 2.f * dot + q2)});
    };
    if (format_ == CellFormat::kBf16) {
        for (size_t i = 0; i < size; ++i) hit(i, DotBf16(cell.bf16.data() + i * dim_, query, dim_));
        return;
    }
    const Eigen::Map<const RowMatrix> v(cell.vectors.data(), size, dim_);
    const Eigen::VectorXf dots = v * Eigen::Map<const Eigen::VectorXf>(query, dim_);
    for (size_t i = 0; i < size; ++i) hit(i, dots[i]);
}

Status InvertedFile::Build(const float* data, size_t n, int dim, const InvertedFileConfig& config) {
    if (dim <= 0) return Status::BadInput("descriptor dimension must be positive");
    if (n == 0) return Status::BadInput("an inverted file needs at least one place");
    if (n > static_cast<size_t>(std::numeric_limits<int>::max()))
        return Status::BadInput("too many places for an inverted file");
    if (config.lists < 0 || config.probes < 1 || config.train_per_list < 1 || config.iterations < 0)
        return Status::BadInput(
            "inverted file: lists must be >= 0, probes and train_per_list >= 1, iterations >= 0");
    dim_ = dim;
    n_ = 0;
    format_ = config.cells;
    const size_t wanted = config.lists > 0 ? static_cast<size_t>(config.lists)
                                           : static_cast<size_t>(std::lround(2 * std::sqrt(n)));
    const size_t lists = std::clamp<size_t>(wanted, 1, n);

    // Lloyd's k-means on a random sample, started from sampled places. (cv::kmeans compares
    // points with centres one pair at a time; here each step is one matrix product, which at a
    // million places is the difference between seconds and minutes.)
    std::mt19937 rng(config.seed);
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    const size_t m = std::min(n, lists * static_cast<size_t>(config.train_per_list));
    for (size_t i = 0; i < m; ++i)
        std::swap(order[i], order[i + std::uniform_int_distribution<size_t>(0, n - 1 - i)(rng)]);
    RowMatrix sample(m, dim);
    for (size_t i = 0; i < m; ++i)
        sample.row(i) = Eigen::Map<const Eigen::RowVectorXf>(data + size_t(order[i]) * dim, dim);
    SetCentres(sample.topRows(lists));
    for (int it = 0; it < config.iterations; ++it) {
        const std::vector<int> assigned = Nearest(sample.data(), m);
        RowMatrix sums = RowMatrix::Zero(lists, dim);
        std::vector<size_t> counts(lists, 0);
        for (size_t i = 0; i < m; ++i) {
            sums.row(assigned[i]) += sample.row(i);
            ++counts[assigned[i]];
        }
        for (size_t c = 0; c < lists; ++c) {
            if (counts[c] > 0)
                sums.row(c) /= static_cast<float>(counts[c]);
            else  // an empty cell restarts at a random sampled place
                sums.row(c) = sample.row(std::uniform_int_distribution<size_t>(0, m - 1)(rng));
        }
        SetCentres(std::move(sums));
    }
    ResetCells(lists);
    Add(data, n);
    return Status::Ok();
}

void InvertedFile::Add(const float* data, size_t count) {
    if (cells_.empty() || count == 0) return;
    const std::vector<int> nearest = Nearest(data, count);
    std::vector<size_t> grow(cells_.size(), 0);
    for (int c : nearest) ++grow[c];
    for (size_t c = 0; c < cells_.size(); ++c) Reserve(static_cast<int>(c), grow[c]);
    for (size_t i = 0; i < count; ++i)
        Append(nearest[i], static_cast<int>(n_ + i), data + i * dim_);
    n_ += count;
}

std::vector<InvertedFileHit> InvertedFile::Search(const float* query, int k, int probes) const {
    if (cells_.empty() || k <= 0) return {};
    const Eigen::Map<const Eigen::VectorXf> q(query, dim_);
    const Eigen::VectorXf coarse = centre_sq_norms_ - 2.f * (centres_ * q);
    std::vector<int> cells(cells_.size());
    std::iota(cells.begin(), cells.end(), 0);
    const auto closer = [&coarse](int a, int b) {
        return coarse[a] < coarse[b] || (coarse[a] == coarse[b] && a < b);
    };
    // Only the probed cells are ranked; the rest only when those hold fewer than k places.
    const size_t ranked = std::min(cells.size(), static_cast<size_t>(std::max(probes, 0)));
    std::partial_sort(cells.begin(), cells.begin() + ranked, cells.end(), closer);
    const float q2 = q.squaredNorm();
    std::vector<InvertedFileHit> hits;
    for (size_t i = 0; i < cells.size(); ++i) {
        if (i >= ranked) {
            if (hits.size() >= static_cast<size_t>(k)) break;
            if (i == ranked) std::sort(cells.begin() + ranked, cells.end(), closer);
        }
        const Cell& cell = *cells_[cells[i]];
        if (!cell.ids.empty()) ScanCell(cell, query, q2, hits);
    }
    const size_t keep = std::min(hits.size(), static_cast<size_t>(k));
    std::partial_sort(hits.begin(), hits.begin() + keep, hits.end(),
                      [](const InvertedFileHit& a, const InvertedFileHit& b) {
                          return a.dist2 < b.dist2 || (a.dist2 == b.dist2 && a.id < b.id);
                      });
    hits.resize(keep);
    return hits;
}

std::vector<char> InvertedFile::Serialize() const {
    std::vector<char> out;
    out.reserve(16 + centres_.size() * sizeof(float) + cells_.size() * 4 + n_ * 4);
    Put(out, static_cast<uint32_t>(cells_.size()));
    Put(out, static_cast<uint32_t>(dim_));
    Put(out, static_cast<uint64_t>(n_));
    const char* c = reinterpret_cast<const char*>(centres_.data());
    out.insert(out.end(), c, c + centres_.size() * sizeof(float));
    for (const auto& shared : cells_) {
        const Cell& cell = *shared;
        Put(out, static_cast<uint32_t>(cell.ids.size()));
        const char* ids = reinterpret_cast<const char*>(cell.ids.data());
        out.insert(out.end(), ids, ids + cell.ids.size() * sizeof(int));
    }
    return out;
}

Status InvertedFile::Deserialize(const char* bytes, size_t size, const RowOf& row, size_t n,
                                 int dim, CellFormat cells) {
    Cursor in(bytes, size);
    uint32_t lists = 0, stored_dim = 0;
    uint64_t stored_n = 0;
    if (!in.Read(&lists, 4) || !in.Read(&stored_dim, 4) || !in.Read(&stored_n, 8))
        return Status::BadInput("inverted file: truncated header");
    if (stored_dim != static_cast<uint32_t>(dim) || stored_n != n)
        return Status::BadInput("inverted file: built over " + std::to_string(stored_n) + " x " +
                                std::to_string(stored_dim) + "-D descriptors, the map has " +
                                std::to_string(n) + " x " + std::to_string(dim) + "-D");
    if (lists == 0 || lists > n)
        return Status::BadInput("inverted file: " + std::to_string(lists) + " cells for " +
                                std::to_string(n) + " places");
    // Every cell needs a centre and a count: refuse a count the bytes cannot hold before
    // allocating for it.
    const uint64_t centre_bytes = uint64_t(lists) * dim * sizeof(float);
    if (centre_bytes + uint64_t(lists) * 4 + n * 4 != in.left())
        return Status::BadInput("inverted file: " + std::to_string(in.left()) +
                                " bytes after the header, " + std::to_string(lists) +
                                " cells over " + std::to_string(n) + " places need " +
                                std::to_string(centre_bytes + uint64_t(lists) * 4 + n * 4));
    RowMatrix centres(lists, dim);
    in.Read(centres.data(), centre_bytes);
    if (!centres.allFinite()) return Status::BadInput("inverted file: a cell centre is not finite");
    dim_ = dim;
    n_ = n;
    format_ = cells;
    SetCentres(std::move(centres));
    ResetCells(lists);
    std::vector<uint8_t> seen(n, 0);
    uint64_t members = 0;
    for (uint32_t c = 0; c < lists; ++c) {
        uint32_t count = 0;
        if (!in.Read(&count, 4) || uint64_t(count) * 4 > in.left() || members + count > n)
            return Status::BadInput("inverted file: cell " + std::to_string(c) +
                                    " holds more places than the map");
        members += count;
        std::vector<int> ids(count);
        in.Read(ids.data(), uint64_t(count) * 4);
        Reserve(static_cast<int>(c), count);
        for (int id : ids) {
            if (id < 0 || static_cast<uint64_t>(id) >= n || seen[id])
                return Status::BadInput("inverted file: cell " + std::to_string(c) +
                                        " lists place " + std::to_string(id) +
                                        (id < 0 || static_cast<uint64_t>(id) >= n
                                             ? ", which the map does not have"
                                             : ", which another cell lists too"));
            seen[id] = 1;
            Append(static_cast<int>(c), id, row(static_cast<size_t>(id)));
        }
    }
    if (members != n || in.left() != 0)
        return Status::BadInput("inverted file: its cells list " + std::to_string(members) +
                                " of the map's " + std::to_string(n) + " places");
    return Status::Ok();
}

}  // namespace coral
