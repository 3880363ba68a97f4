#include "common/map/PlaceIndex.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>

#include <spdlog/spdlog.h>

#include "common/core/Checksum.hpp"
#include "common/core/InputFile.hpp"
#include "common/map/BinaryIo.hpp"
#include "common/map/Flann.hpp"

namespace coral {
namespace {

using FlannIndex = flann::NNIndex<flann::L2<float>>;
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr char kIndexMagic[8] = {'C', 'O', 'R', 'A', 'L', 'I', 'D', 'X'};
constexpr uint32_t kIndexVersion = 1;

struct IndexFileHeader {
    char magic[8];
    uint32_t version;
    uint32_t kind;  // 1 = kmeans, 2 = kdtree
    uint32_t dim;
    uint32_t descriptors_crc;
    uint64_t count;
    uint64_t blob_size;  // FLANN's serialised index, then a CRC-32C over the whole file
};
static_assert(sizeof(IndexFileHeader) == 40);

uint32_t KindCode(const std::string& kind) {
    return kind == "kmeans" ? 1 : kind == "kdtree" ? 2 : 0;
}
std::string KindName(uint32_t code) { return code == 1 ? "kmeans" : code == 2 ? "kdtree" : "?"; }

// Top-k of squared distances, nearest first, as L2 distances.
std::vector<Match> TopK(const float* dist2, size_t n, int k) {
    std::vector<int> order(n);
    for (size_t i = 0; i < n; ++i) order[i] = static_cast<int>(i);
    const auto less = [dist2](int a, int b) {
        return dist2[a] < dist2[b] || (dist2[a] == dist2[b] && a < b);
    };
    std::partial_sort(order.begin(), order.begin() + k, order.end(), less);
    std::vector<Match> out(k);
    for (int i = 0; i < k; ++i) out[i] = {order[i], std::sqrt(std::max(0.f, dist2[order[i]]))};
    return out;
}

}  // namespace

struct PlaceIndex::Impl {
    IndexConfig config;
    int dim = 0;
    size_t n = 0;
    std::vector<float> data;   // n x dim, row-major; FLANN points into it
    Eigen::VectorXf sq_norms;  // |d_i|^2 for the exact search
    std::string kind = "linear";
    std::unique_ptr<FlannIndex> flann;

    Status Assign(size_t count, int d, const std::function<const Descriptor&(size_t)>& get) {
        if (d <= 0) return Status::BadInput("descriptor dimension must be positive");
        std::vector<float> buf(count * static_cast<size_t>(d));
        for (size_t i = 0; i < count; ++i) {
            const Descriptor& desc = get(i);
            if (static_cast<int>(desc.size()) != d)
                return Status::BadInput("descriptor " + std::to_string(i) + " has length " +
                                        std::to_string(desc.size()) + ", expected " +
                                        std::to_string(d));
            std::copy(desc.begin(), desc.end(), buf.begin() + i * d);
        }
        flann.reset();
        data = std::move(buf);
        dim = d;
        n = count;
        sq_norms = Eigen::Map<const RowMatrix>(data.data(), n, dim).rowwise().squaredNorm();
        return Status::Ok();
    }

    std::string WantedKind() const {
        if (config.kind != "auto") return config.kind;
        return n >= static_cast<size_t>(std::max(config.auto_flann_min_places, 1)) ? "kmeans"
                                                                                   : "linear";
    }

    std::unique_ptr<FlannIndex> MakeFlann(const std::string& k) const {
        flann::Matrix<float> m(const_cast<float*>(data.data()), n, dim);
        if (k == "kmeans")
            return std::make_unique<flann::KMeansIndex<flann::L2<float>>>(
                m, flann::KMeansIndexParams(config.kmeans_branching, config.kmeans_iterations,
                                            flann::FLANN_CENTERS_RANDOM, config.kmeans_cb_index));
        return std::make_unique<flann::KDTreeIndex<flann::L2<float>>>(
            m, flann::KDTreeIndexParams(config.kdtree_trees));
    }

    Status BuildIndex() {
        flann.reset();
        kind = WantedKind();
        if (kind != "linear" && kind != "kmeans" && kind != "kdtree")
            return Status::BadInput("index kind '" + config.kind +
                                    "' (use auto, linear, kmeans, kdtree)");
        // A tree over fewer places than one k-means branch is pointless; search exactly.
        if (kind == "linear" || n < static_cast<size_t>(std::max(config.kmeans_branching, 2))) {
            kind = "linear";
            return Status::Ok();
        }
        try {
            flann::seed_random(config.seed);
            flann = MakeFlann(kind);
            flann->buildIndex();
        } catch (const std::exception& e) {
            flann.reset();
            return Status::Internal(std::string("FLANN build failed: ") + e.what());
        }
        return Status::Ok();
    }

    Status LoadFile(const std::string& path, uint64_t max_bytes);

    uint32_t DescriptorsCrc() const { return Crc32c(data.data(), data.size() * sizeof(float)); }

    std::vector<Match> QueryFlann(const float* q, int k) const {
        std::vector<size_t> idx(k);
        std::vector<float> d2(k);
        flann::Matrix<float> qm(const_cast<float*>(q), 1, dim);
        flann::Matrix<size_t> im(idx.data(), 1, k);
        flann::Matrix<float> dm(d2.data(), 1, k);
        flann::SearchParams sp(config.checks);
        sp.cores = 1;
        const int found = flann->knnSearch(qm, im, dm, k, sp);
        std::vector<Match> out;
        for (int i = 0; i < std::min(found, k); ++i)
            if (idx[i] < n)
                out.push_back({static_cast<int>(idx[i]), std::sqrt(std::max(0.f, d2[i]))});
        return out;
    }
};

PlaceIndex::PlaceIndex(const IndexConfig& config) : impl_(std::make_unique<Impl>()) {
    impl_->config = config;
}
PlaceIndex::~PlaceIndex() = default;
PlaceIndex::PlaceIndex(PlaceIndex&&) noexcept = default;
PlaceIndex& PlaceIndex::operator=(PlaceIndex&&) noexcept = default;

Status PlaceIndex::Build(const std::vector<Descriptor>& descriptors, int dim) {
    Status s = impl_->Assign(descriptors.size(), dim,
                             [&](size_t i) -> const Descriptor& { return descriptors[i]; });
    return s.ok() ? impl_->BuildIndex() : s;
}

Status PlaceIndex::Build(const PlaceMap& map) {
    Status s =
        impl_->Assign(map.places.size(), map.descriptor_dim,
                      [&](size_t i) -> const Descriptor& { return map.places[i].descriptor; });
    return s.ok() ? impl_->BuildIndex() : s;
}

Status PlaceIndex::Add(const std::vector<Descriptor>& descriptors) {
    if (impl_->dim == 0) return Status::BadInput("Add before Build: the dimension is unknown");
    for (size_t i = 0; i < descriptors.size(); ++i)
        if (static_cast<int>(descriptors[i].size()) != impl_->dim)
            return Status::BadInput("added descriptor " + std::to_string(i) + " has length " +
                                    std::to_string(descriptors[i].size()) + ", expected " +
                                    std::to_string(impl_->dim));
    impl_->flann.reset();  // FLANN points into data, which may move
    for (const Descriptor& d : descriptors)
        impl_->data.insert(impl_->data.end(), d.begin(), d.end());
    impl_->n += descriptors.size();
    impl_->sq_norms = Eigen::Map<const RowMatrix>(impl_->data.data(), impl_->n, impl_->dim)
                          .rowwise()
                          .squaredNorm();
    return impl_->BuildIndex();
}

Status PlaceIndex::Save(const std::string& path) const {
    if (!impl_->flann) return Status::Ok();
    char* blob = nullptr;
    size_t blob_size = 0;
    std::FILE* mem = open_memstream(&blob, &blob_size);
    if (!mem) return Status::Internal("open_memstream failed");
    try {
        impl_->flann->saveIndex(mem);
    } catch (const std::exception& e) {
        std::fclose(mem);
        std::free(blob);
        return Status::Internal(std::string("FLANN save failed: ") + e.what());
    }
    std::fclose(mem);
    IndexFileHeader h{};
    std::memcpy(h.magic, kIndexMagic, sizeof(kIndexMagic));
    h.version = kIndexVersion;
    h.kind = KindCode(impl_->kind);
    h.dim = static_cast<uint32_t>(impl_->dim);
    h.descriptors_crc = impl_->DescriptorsCrc();
    h.count = impl_->n;
    h.blob_size = blob_size;
    AtomicFileWriter out;
    Status s = out.Open(path);
    if (s.ok()) s = WritePod(out, h);
    if (s.ok()) s = out.Write(blob, blob_size);
    std::free(blob);
    if (s.ok()) s = WritePod(out, out.crc());
    if (s.ok()) s = out.Commit();
    return s;
}

// Reads a saved FLANN index over the descriptors already assigned.
Status PlaceIndex::Impl::LoadFile(const std::string& path, uint64_t max_bytes) {
    Impl& m = *this;
    const int dim = m.dim;
    auto file_or = InputFile::Open(path);
    if (!file_or.ok()) return file_or.status();
    const InputFile& file = *file_or;
    const std::string where = "index " + path + ": ";
    const uint64_t size = file.size();
    if (size < sizeof(IndexFileHeader) + 4)
        return Status::BadInput(where + "truncated (" + std::to_string(size) + " bytes)");
    // The header first: the rest is read only once its size is the file's and within the cap.
    IndexFileHeader h{};
    if (Status s = file.ReadExact(0, &h, sizeof(h)); !s.ok()) return s;
    if (std::memcmp(h.magic, kIndexMagic, sizeof(kIndexMagic)) != 0)
        return Status::BadInput(where + "not a CORAL index file (bad magic)");
    if (h.version != kIndexVersion)
        return Status::BadInput(where + "format version " + std::to_string(h.version) +
                                ", this build reads " + std::to_string(kIndexVersion));
    const uint64_t blob_in_file = size - sizeof(h) - 4;
    if (h.blob_size != blob_in_file)
        return Status::BadInput(
            where + (h.blob_size > blob_in_file ? "truncated: " : "size mismatch: ") +
            std::to_string(size) + " bytes, header says a " + std::to_string(h.blob_size) +
            "-byte FLANN index plus " + std::to_string(sizeof(h) + 4));
    if (Status s = file.CheckSize(max_bytes); !s.ok())
        return Status::BadInput("index " + s.message());
    auto bytes_or = file.ReadExact(0, static_cast<size_t>(size));
    if (!bytes_or.ok()) return bytes_or.status();
    const std::vector<char>& bytes = *bytes_or;
    uint32_t stored = 0;
    std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
    if (Crc32c(bytes.data(), bytes.size() - 4) != stored)
        return Status::BadInput(where + "checksum mismatch (file is corrupted)");
    if (h.dim != static_cast<uint32_t>(dim) || h.count != m.n)
        return Status::BadInput(where + "built over other descriptors (" + std::to_string(h.count) +
                                " x " + std::to_string(h.dim) + "-D, the map has " +
                                std::to_string(m.n) + " x " + std::to_string(dim) +
                                "-D); rebuild it");
    if (h.descriptors_crc != m.DescriptorsCrc())
        return Status::BadInput(where +
                                "built over other descriptors (same count, different "
                                "values: the map changed since); rebuild it");
    const std::string kind = KindName(h.kind);
    if (kind == "?")
        return Status::BadInput(where + "unknown index kind " + std::to_string(h.kind));
    std::FILE* mem = fmemopen(const_cast<char*>(bytes.data() + sizeof(h)), h.blob_size, "rb");
    if (!mem) return Status::Internal("fmemopen failed");
    try {
        auto index = m.MakeFlann(kind);
        index->loadIndex(mem);
        std::fclose(mem);
        if (index->size() != m.n || static_cast<int>(index->veclen()) != dim)
            return Status::BadInput(where + "FLANN index size does not match the descriptors");
        m.flann = std::move(index);
        m.kind = kind;
    } catch (const std::exception& e) {
        std::fclose(mem);
        return Status::BadInput(where + "FLANN could not read it: " + e.what());
    }
    return Status::Ok();
}

Status PlaceIndex::Load(const std::string& path, const std::vector<Descriptor>& descriptors,
                        int dim, uint64_t max_bytes) {
    Status s = impl_->Assign(descriptors.size(), dim,
                             [&](size_t i) -> const Descriptor& { return descriptors[i]; });
    return s.ok() ? impl_->LoadFile(path, max_bytes) : s;
}

Status PlaceIndex::Load(const std::string& path, const PlaceMap& map, uint64_t max_bytes) {
    Status s =
        impl_->Assign(map.places.size(), map.descriptor_dim,
                      [&](size_t i) -> const Descriptor& { return map.places[i].descriptor; });
    return s.ok() ? impl_->LoadFile(path, max_bytes) : s;
}

std::vector<Match> PlaceIndex::Query(const Descriptor& query, int k) const {
    const Impl& m = *impl_;
    if (static_cast<int>(query.size()) != m.dim || m.n == 0 || k <= 0) return {};
    k = static_cast<int>(std::min<size_t>(k, m.n));
    if (m.flann) return m.QueryFlann(query.data(), k);
    const Eigen::Map<const RowMatrix> db(m.data.data(), m.n, m.dim);
    const Eigen::Map<const Eigen::VectorXf> q(query.data(), m.dim);
    const Eigen::VectorXf d2 = (m.sq_norms - 2.f * (db * q)).array() + q.squaredNorm();
    return TopK(d2.data(), m.n, k);
}

std::vector<std::vector<Match>> PlaceIndex::QueryBatch(const std::vector<Descriptor>& queries,
                                                       int k) const {
    const Impl& m = *impl_;
    std::vector<std::vector<Match>> out(queries.size());
    if (m.flann || m.n == 0 || k <= 0) {
        for (size_t i = 0; i < queries.size(); ++i) out[i] = Query(queries[i], k);
        return out;
    }
    k = static_cast<int>(std::min<size_t>(k, m.n));
    const Eigen::Map<const RowMatrix> db(m.data.data(), m.n, m.dim);
    constexpr size_t kChunk = 256;  // bounds the distance matrix to kChunk x n
    for (size_t start = 0; start < queries.size(); start += kChunk) {
        const size_t count = std::min(kChunk, queries.size() - start);
        RowMatrix q(count, m.dim);
        std::vector<bool> valid(count, false);
        for (size_t i = 0; i < count; ++i) {
            const Descriptor& d = queries[start + i];
            valid[i] = static_cast<int>(d.size()) == m.dim;
            if (valid[i])
                q.row(i) = Eigen::Map<const Eigen::RowVectorXf>(d.data(), m.dim);
            else
                q.row(i).setZero();
        }
        // Column j of dots holds query j against every place.
        const Eigen::MatrixXf dots = db * q.transpose();
        for (size_t i = 0; i < count; ++i) {
            if (!valid[i]) continue;
            const Eigen::VectorXf d2 =
                (m.sq_norms - 2.f * dots.col(i)).array() + q.row(i).squaredNorm();
            out[start + i] = TopK(d2.data(), m.n, k);
        }
    }
    return out;
}

size_t PlaceIndex::size() const { return impl_->n; }
int PlaceIndex::dim() const { return impl_->dim; }
std::string PlaceIndex::kind() const { return impl_->kind; }
const IndexConfig& PlaceIndex::config() const { return impl_->config; }

std::string IndexPathFor(const std::string& map_path) { return map_path + ".index"; }

Result<PlaceIndex> LoadOrBuildIndex(const PlaceMap& map, const std::string& map_path,
                                    const IndexConfig& config, bool save_if_built,
                                    uint64_t max_bytes) {
    const std::string index_path = IndexPathFor(map_path);
    const bool wants_flann =
        config.kind == "kmeans" || config.kind == "kdtree" ||
        (config.kind == "auto" &&
         map.places.size() >= static_cast<size_t>(std::max(config.auto_flann_min_places, 1)));
    if (wants_flann) {
        PlaceIndex loaded(config);
        const Status s = loaded.Load(index_path, map, max_bytes);
        if (s.ok() && (config.kind == "auto" || loaded.kind() == config.kind)) return loaded;
        if (s.code() != StatusCode::kNotFound)
            spdlog::warn("not using saved index: {}; rebuilding",
                         s.ok() ? "kind differs" : s.message());
    }
    PlaceIndex index(config);
    Status s = index.Build(map);
    if (!s.ok()) return s;
    if (save_if_built && index.kind() != "linear") {
        s = index.Save(index_path);
        if (!s.ok()) return s;
    }
    return index;
}

}  // namespace coral
