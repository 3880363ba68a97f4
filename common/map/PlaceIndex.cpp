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
#include "common/map/InvertedFile.hpp"

namespace coral {
namespace {

using FlannIndex = flann::NNIndex<flann::L2<float>>;
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr char kIndexMagic[8] = {'C', 'O', 'R', 'A', 'L', 'I', 'D', 'X'};
constexpr uint32_t kIndexVersion = 1;

struct IndexFileHeader {
    char magic[8];
    uint32_t version;
    uint32_t kind;  // 1 = kmeans, 2 = kdtree, 3 = ivf
    uint32_t dim;
    uint32_t descriptors_crc;
    uint64_t count;
    uint64_t blob_size;  // the serialised index, then a CRC-32C over the whole file
};
static_assert(sizeof(IndexFileHeader) == 40);

uint32_t KindCode(const std::string& kind) {
    return kind == "kmeans" ? 1 : kind == "kdtree" ? 2 : kind == "ivf" ? 3 : 0;
}
std::string KindName(uint32_t code) {
    return code == 1 ? "kmeans" : code == 2 ? "kdtree" : code == 3 ? "ivf" : "?";
}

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

CellFormat CellFormatOf(const IndexConfig& c) {
    return c.ivf_cells == "bf16" ? CellFormat::kBf16 : CellFormat::kFp32;
}

}  // namespace

Status IndexConfig::Validate() const {
    if (kind != "auto" && kind != "linear" && kind != "ivf" && kind != "kmeans" && kind != "kdtree")
        return Status::BadInput("index.kind '" + kind +
                                "' (use auto, linear, ivf, kmeans, kdtree)");
    if (auto_flann_min_places < 1)
        return Status::BadInput("index.auto_flann_min_places must be >= 1");
    if (kmeans_branching < 2) return Status::BadInput("index.kmeans_branching must be >= 2");
    if (kmeans_iterations < -1)
        return Status::BadInput("index.kmeans_iterations must be >= -1 (-1: until it converges)");
    if (kdtree_trees < 1) return Status::BadInput("index.kdtree_trees must be >= 1");
    if (checks < 1) return Status::BadInput("index.checks must be >= 1");
    if (ivf_lists < 0)
        return Status::BadInput("index.ivf_lists must be >= 0 (0: sqrt of the places)");
    if (ivf_probes < 1) return Status::BadInput("index.ivf_probes must be >= 1");
    if (ivf_cells != "fp32" && ivf_cells != "bf16")
        return Status::BadInput("index.ivf_cells '" + ivf_cells + "' (use fp32 or bf16)");
    return Status::Ok();
}

struct PlaceIndex::Impl {
    IndexConfig config;
    int dim = 0;
    size_t n = 0;
    // n x dim, row-major, for exact search and FLANN (which points into it); an inverted file
    // keeps the descriptors in its cells instead, and this stays empty.
    std::vector<float> data;
    Eigen::VectorXf sq_norms;  // |d_i|^2 for the exact search
    uint32_t crc = 0;          // CRC-32C of the n descriptors, in order (saved with the index)
    std::string kind = "linear";
    std::unique_ptr<FlannIndex> flann;
    std::unique_ptr<InvertedFile> ivf;

    using Get = std::function<const Descriptor&(size_t)>;

    // Every descriptor has length d; their CRC, without copying them.
    static Status CheckAll(size_t count, int d, const Get& get, uint32_t& crc_out) {
        if (d <= 0) return Status::BadInput("descriptor dimension must be positive");
        uint32_t c = 0;
        for (size_t i = 0; i < count; ++i) {
            const Descriptor& desc = get(i);
            if (static_cast<int>(desc.size()) != d)
                return Status::BadInput("descriptor " + std::to_string(i) + " has length " +
                                        std::to_string(desc.size()) + ", expected " +
                                        std::to_string(d));
            c = Crc32c(desc.data(), desc.size() * sizeof(float), c);
        }
        crc_out = c;
        return Status::Ok();
    }

    Status Assign(size_t count, int d, const Get& get) {
        uint32_t c = 0;
        if (Status s = CheckAll(count, d, get, c); !s.ok()) return s;
        Fill(count, d, get, c);
        return Status::Ok();
    }

    // Copies descriptors CheckAll has passed (their CRC c) into data.
    void Fill(size_t count, int d, const Get& get, uint32_t c) {
        std::vector<float> buf(count * static_cast<size_t>(d));
        for (size_t i = 0; i < count; ++i)
            std::copy(get(i).begin(), get(i).end(), buf.begin() + i * d);
        flann.reset();
        ivf.reset();
        data = std::move(buf);
        dim = d;
        n = count;
        crc = c;
        sq_norms = Eigen::Map<const RowMatrix>(data.data(), n, dim).rowwise().squaredNorm();
    }

    // The inverted file holds the descriptors from here on.
    void DropRows() {
        std::vector<float>().swap(data);
        sq_norms.resize(0);
    }

    std::string WantedKind() const {
        if (config.kind != "auto") return config.kind;
        return n >= static_cast<size_t>(std::max(config.auto_flann_min_places, 1)) ? "ivf"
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

    InvertedFileConfig IvfConfig() const {
        InvertedFileConfig c;
        c.lists = config.ivf_lists;
        c.probes = config.ivf_probes;
        c.cells = CellFormatOf(config);
        c.seed = config.seed;
        return c;
    }

    Status BuildIndex() {
        flann.reset();
        ivf.reset();
        kind = WantedKind();
        if (Status s = config.Validate(); !s.ok()) return s;
        // A tree over fewer places than one k-means branch is pointless; search exactly.
        if (kind == "linear" || n < static_cast<size_t>(std::max(config.kmeans_branching, 2))) {
            kind = "linear";
            return Status::Ok();
        }
        if (kind == "ivf") {
            auto built = std::make_unique<InvertedFile>();
            if (Status s = built->Build(data.data(), n, dim, IvfConfig()); !s.ok()) return s;
            ivf = std::move(built);
            DropRows();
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

    Status LoadFile(const std::string& path, uint64_t max_bytes, size_t count, int d,
                    const Get& get);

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

    std::vector<Match> QueryIvf(const float* q, int k) const {
        std::vector<Match> out;
        for (const InvertedFileHit& h : ivf->Search(q, k, config.ivf_probes))
            out.push_back({h.id, std::sqrt(h.dist2)});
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

Result<PlaceIndex> PlaceIndex::Copy() const {
    const Impl& m = *impl_;
    PlaceIndex out(m.config);
    Impl& c = *out.impl_;
    c.dim = m.dim;
    c.n = m.n;
    c.data = m.data;
    c.sq_norms = m.sq_norms;
    c.crc = m.crc;
    c.kind = m.kind;
    if (m.ivf) c.ivf = std::make_unique<InvertedFile>(*m.ivf);
    if (m.flann)
        if (Status s = c.BuildIndex(); !s.ok()) return s;
    return out;
}

Status PlaceIndex::Add(const std::vector<Descriptor>& descriptors) {
    if (impl_->dim == 0) return Status::BadInput("Add before Build: the dimension is unknown");
    for (size_t i = 0; i < descriptors.size(); ++i)
        if (static_cast<int>(descriptors[i].size()) != impl_->dim)
            return Status::BadInput("added descriptor " + std::to_string(i) + " has length " +
                                    std::to_string(descriptors[i].size()) + ", expected " +
                                    std::to_string(impl_->dim));
    Impl& m = *impl_;
    std::vector<float> rows;
    rows.reserve(descriptors.size() * m.dim);
    for (const Descriptor& d : descriptors) rows.insert(rows.end(), d.begin(), d.end());
    m.crc = Crc32c(rows.data(), rows.size() * sizeof(float), m.crc);
    // The inverted file keeps its cells and files the new places into them; its centres were
    // trained on the places before, which a map growing by a few places keeps representative.
    if (m.ivf) {
        m.ivf->Add(rows.data(), descriptors.size());
        m.n += descriptors.size();
        return Status::Ok();
    }
    m.flann.reset();  // FLANN points into data, which may move
    m.data.insert(m.data.end(), rows.begin(), rows.end());
    m.n += descriptors.size();
    m.sq_norms = Eigen::Map<const RowMatrix>(m.data.data(), m.n, m.dim).rowwise().squaredNorm();
    return m.BuildIndex();
}

namespace {

// FLANN writes to a FILE*; this collects what it writes.
Status SerializeFlann(const FlannIndex& flann, std::vector<char>& out) {
    char* blob = nullptr;
    size_t blob_size = 0;
    std::FILE* mem = open_memstream(&blob, &blob_size);
    if (!mem) return Status::Internal("open_memstream failed");
    try {
        const_cast<FlannIndex&>(flann).saveIndex(mem);
    } catch (const std::exception& e) {
        std::fclose(mem);
        std::free(blob);
        return Status::Internal(std::string("FLANN save failed: ") + e.what());
    }
    std::fclose(mem);
    out.assign(blob, blob + blob_size);
    std::free(blob);
    return Status::Ok();
}

}  // namespace

Status PlaceIndex::Save(const std::string& path) const {
    if (!impl_->flann && !impl_->ivf) return Status::Ok();
    std::vector<char> blob;
    if (impl_->ivf)
        blob = impl_->ivf->Serialize();
    else if (Status s = SerializeFlann(*impl_->flann, blob); !s.ok())
        return s;
    IndexFileHeader h{};
    std::memcpy(h.magic, kIndexMagic, sizeof(kIndexMagic));
    h.version = kIndexVersion;
    h.kind = KindCode(impl_->kind);
    h.dim = static_cast<uint32_t>(impl_->dim);
    h.descriptors_crc = impl_->crc;
    h.count = impl_->n;
    h.blob_size = blob.size();
    AtomicFileWriter out;
    Status s = out.Open(path);
    if (s.ok()) s = WritePod(out, h);
    if (s.ok()) s = out.Write(blob.data(), blob.size());
    if (s.ok()) s = WritePod(out, out.crc());
    if (s.ok()) s = out.Commit();
    return s;
}

// Reads a saved index over the count descriptors get(i) (all of length dim). An inverted file
// takes them into its cells; FLANN gets a copy to point into.
Status PlaceIndex::Impl::LoadFile(const std::string& path, uint64_t max_bytes, size_t count,
                                  int dim, const Get& get) {
    Impl& m = *this;
    uint32_t descriptors_crc = 0;
    if (Status s = CheckAll(count, dim, get, descriptors_crc); !s.ok()) return s;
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
            "-byte index plus " + std::to_string(sizeof(h) + 4));
    if (Status s = file.CheckSize(max_bytes); !s.ok())
        return Status::BadInput("index " + s.message());
    auto bytes_or = file.ReadExact(0, static_cast<size_t>(size));
    if (!bytes_or.ok()) return bytes_or.status();
    const std::vector<char>& bytes = *bytes_or;
    uint32_t stored = 0;
    std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
    if (Crc32c(bytes.data(), bytes.size() - 4) != stored)
        return Status::BadInput(where + "checksum mismatch (file is corrupted)");
    if (h.dim != static_cast<uint32_t>(dim) || h.count != count)
        return Status::BadInput(where + "built over other descriptors (" + std::to_string(h.count) +
                                " x " + std::to_string(h.dim) + "-D, the map has " +
                                std::to_string(count) + " x " + std::to_string(dim) +
                                "-D); rebuild it");
    if (h.descriptors_crc != descriptors_crc)
        return Status::BadInput(where +
                                "built over other descriptors (same count, different "
                                "values: the map changed since); rebuild it");
    const std::string kind = KindName(h.kind);
    if (kind == "?")
        return Status::BadInput(where + "unknown index kind " + std::to_string(h.kind));
    if (kind == "ivf") {
        auto index = std::make_unique<InvertedFile>();
        const auto row = [&get](size_t i) { return get(i).data(); };
        if (Status s = index->Deserialize(bytes.data() + sizeof(h), h.blob_size, row, count, dim,
                                          CellFormatOf(m.config));
            !s.ok())
            return Status::BadInput(where + s.message());
        m.flann.reset();
        m.DropRows();
        m.ivf = std::move(index);
        m.dim = dim;
        m.n = count;
        m.crc = descriptors_crc;
        m.kind = kind;
        return Status::Ok();
    }
    m.Fill(count, dim, get, descriptors_crc);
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
    return impl_->LoadFile(path, max_bytes, descriptors.size(), dim,
                           [&](size_t i) -> const Descriptor& { return descriptors[i]; });
}

Status PlaceIndex::Load(const std::string& path, const PlaceMap& map, uint64_t max_bytes) {
    return impl_->LoadFile(path, max_bytes, map.places.size(), map.descriptor_dim,
                           [&](size_t i) -> const Descriptor& { return map.places[i].descriptor; });
}

std::vector<Match> PlaceIndex::Query(const Descriptor& query, int k) const {
    const Impl& m = *impl_;
    if (static_cast<int>(query.size()) != m.dim || m.n == 0 || k <= 0) return {};
    k = static_cast<int>(std::min<size_t>(k, m.n));
    if (m.flann) return m.QueryFlann(query.data(), k);
    if (m.ivf) return m.QueryIvf(query.data(), k);
    const Eigen::Map<const RowMatrix> db(m.data.data(), m.n, m.dim);
    const Eigen::Map<const Eigen::VectorXf> q(query.data(), m.dim);
    const Eigen::VectorXf d2 = (m.sq_norms - 2.f * (db * q)).array() + q.squaredNorm();
    return TopK(d2.data(), m.n, k);
}

std::vector<std::vector<Match>> PlaceIndex::QueryBatch(const std::vector<Descriptor>& queries,
                                                       int k) const {
    const Impl& m = *impl_;
    std::vector<std::vector<Match>> out(queries.size());
    if (m.flann || m.ivf || m.n == 0 || k <= 0) {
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
        config.kind == "ivf" || config.kind == "kmeans" || config.kind == "kdtree" ||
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
