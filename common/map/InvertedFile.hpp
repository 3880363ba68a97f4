#pragma once
// Inverted-file index (IVF) over descriptors: a k-means quantizer splits the places into cells,
// each cell keeps its places' descriptors side by side, and a query scans exactly only the
// `probes` cells whose centres are nearest to it (Jegou, Douze, Schmid, "Product quantization for
// nearest neighbor search", TPAMI 2011, section IV.A, without the product quantizer).
// Against FLANN's trees it reads memory in long runs instead of one place at a time, saves as a
// few megabytes of cell members (the descriptors come from the map), and adds a place by
// appending it to its nearest cell instead of rebuilding.
// A copy shares the cells with its original, and Add copies only the cells it changes (a map
// of a million places that grows by one copies one cell of about 500 places, not the index).
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "common/core/Status.hpp"

namespace coral {

// How a cell keeps its places' descriptors: as they are, or as bfloat16 (the upper 16 bits of
// each float, rounded to nearest even: 8 significant bits), which halves the cells' memory and
// what a query reads; distances are then those of the rounded descriptors.
enum class CellFormat { kFp32, kBf16 };

struct InvertedFileConfig {
    int lists = 0;            // cells; 0: round(2 sqrt(places)) (2,000 at 1M places)
    int probes = 8;           // cells scanned per query
    int train_per_list = 32;  // k-means trains on this many sampled places per cell
    int iterations = 8;       // Lloyd iterations
    unsigned seed = 1;        // sample and initial centres
    CellFormat cells = CellFormat::kFp32;
};

struct InvertedFileHit {
    int id = -1;        // row of the data the index was built over
    float dist2 = 0.f;  // squared L2 distance
};

class InvertedFile {
  public:
    // data: n x dim, row-major; the index copies what it needs.
    Status Build(const float* data, size_t n, int dim, const InvertedFileConfig& config);
    // Appends count rows (ids size() .. size()+count-1) to their nearest cells.
    void Add(const float* data, size_t count);
    // The k nearest of the places in the probed cells, nearest first; more cells are scanned
    // when the probed ones hold fewer than k places.
    std::vector<InvertedFileHit> Search(const float* query, int k, int probes) const;

    // Centres and cell members (ids), not the descriptors: Deserialize takes those from the
    // rows the index was built over (row(i): dim floats of place i) and checks that every id is
    // in exactly one cell.
    std::vector<char> Serialize() const;
    using RowOf = std::function<const float*(size_t)>;
    Status Deserialize(const char* bytes, size_t size, const RowOf& row, size_t n, int dim,
                       CellFormat cells = CellFormat::kFp32);

    size_t size() const { return n_; }
    int lists() const { return static_cast<int>(cells_.size()); }
    CellFormat cell_format() const { return format_; }

  private:
    using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    struct Cell {
        std::vector<int> ids;
        std::vector<float> vectors;   // ids.size() x dim, row-major (CellFormat::kFp32)
        std::vector<uint16_t> bf16;   // the same as bfloat16 (CellFormat::kBf16)
        std::vector<float> sq_norms;  // of the descriptors as stored
    };
    // The cell, copied first when another copy of the index shares it.
    Cell& Writable(int cell);
    void ResetCells(size_t lists);
    void Reserve(int cell, size_t more);
    void Append(int cell, int id, const float* row);
    void SetCentres(RowMatrix centres);
    // Nearest centre of each of the rows (one matrix product per chunk).
    std::vector<int> Nearest(const float* rows, size_t count) const;

    // Squared distances from the query to every place of the cell, appended to hits.
    void ScanCell(const Cell& cell, const float* query, float q2,
                  std::vector<InvertedFileHit>& hits) const;

    int dim_ = 0;
    size_t n_ = 0;
    CellFormat format_ = CellFormat::kFp32;
    RowMatrix centres_;
    Eigen::VectorXf centre_sq_norms_;
    std::vector<std::shared_ptr<Cell>> cells_;  // shared between copies; written only alone
};

}  // namespace coral
