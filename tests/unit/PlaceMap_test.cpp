// Reference map file: round trip, corruption / truncation / dimension errors, atomic writes,
// the size cap (sparse terabyte files), and places that are invalid though correctly checksummed.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <thread>

#include "common/core/AtomicFile.hpp"
#include "common/core/Checksum.hpp"
#include "common/map/PlaceMap.hpp"

namespace fs = std::filesystem;
using namespace coral;

namespace {

PlaceMap MakeMap(size_t count, int dim, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> g(0.f, 1.f);
    PlaceMap map;
    map.descriptor_dim = dim;
    map.model_fingerprint = "fp-" + std::to_string(seed);
    map.created_unix_s = 1700000000 + seed;
    for (size_t i = 0; i < count; ++i) {
        Place p;
        p.descriptor.resize(dim);
        for (float& v : p.descriptor) v = g(rng);
        p.T_world_lidar =
            Eigen::Translation3d(g(rng) * 100, g(rng) * 100, g(rng)) *
            Eigen::AngleAxisd(g(rng), Eigen::Vector3d(g(rng), g(rng), 1).normalized());
        p.run = "run" + std::to_string(i % 3);
        p.frame = static_cast<int>(i);
        p.stamp = 1000000000LL * static_cast<int64_t>(i) + 17;
        p.condition = i % 2 ? "night" : "overcast";
        if (i % 3 != 2)  // some places without geometry
            for (size_t k = 0; k < 10 + i; ++k) p.geometry.push_back(static_cast<uint8_t>(rng()));
        map.places.push_back(std::move(p));
    }
    map.geometry_window = {80, 80, 1.0, false, -2.0, 3.1};
    return map;
}

void ExpectSameMap(const PlaceMap& a, const PlaceMap& b) {
    ASSERT_EQ(a.descriptor_dim, b.descriptor_dim);
    EXPECT_EQ(a.model_fingerprint, b.model_fingerprint);
    EXPECT_EQ(a.created_unix_s, b.created_unix_s);
    ASSERT_EQ(a.places.size(), b.places.size());
    for (size_t i = 0; i < a.places.size(); ++i) {
        const Place& p = a.places[i];
        const Place& q = b.places[i];
        EXPECT_EQ(p.descriptor, q.descriptor);
        EXPECT_TRUE(p.T_world_lidar.matrix() == q.T_world_lidar.matrix());
        EXPECT_EQ(p.run, q.run);
        EXPECT_EQ(p.frame, q.frame);
        EXPECT_EQ(p.stamp, q.stamp);
        EXPECT_EQ(p.condition, q.condition);
        EXPECT_EQ(p.geometry, q.geometry);
    }
    EXPECT_EQ(a.geometry_window.rows, b.geometry_window.rows);
    EXPECT_EQ(a.geometry_window.cols, b.geometry_window.cols);
    EXPECT_EQ(a.geometry_window.cell_size_m, b.geometry_window.cell_size_m);
    EXPECT_EQ(a.geometry_window.forward, b.geometry_window.forward);
    EXPECT_EQ(a.geometry_window.min_height_m, b.geometry_window.min_height_m);
    EXPECT_EQ(a.geometry_window.max_height_m, b.geometry_window.max_height_m);
    EXPECT_EQ(a.geometry_window.sampling, b.geometry_window.sampling);
}

constexpr uint64_t kTerabyte = 1ull << 40;

// Byte offset of place `index` in the file SavePlaceMap writes for map (layout: docs/map.md).
size_t PlaceOffset(const PlaceMap& map, size_t index) {
    size_t offset = 40 + 2 + map.model_fingerprint.size() + 30;  // + the geometry window
    for (size_t i = 0; i < index; ++i)
        offset += 4 * map.descriptor_dim + 12 * 8 + 4 + 8 + 2 + map.places[i].run.size() + 2 +
                  map.places[i].condition.size() + 4 + map.places[i].geometry.size();
    return offset;
}

// Overwrites bytes at offset and recomputes the trailing CRC-32C, so only the content is wrong.
void Patch(std::vector<char>& bytes, size_t offset, const void* value, size_t n) {
    std::memcpy(bytes.data() + offset, value, n);
    const uint32_t crc = Crc32c(bytes.data(), bytes.size() - 4);
    std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);
}

// A valid-looking map header (version 1) that declares file_size bytes.
std::vector<char> MapHeader(uint32_t dim, uint64_t count, uint64_t file_size) {
    std::vector<char> h(42, 0);  // fixed header + an empty fingerprint
    std::memcpy(h.data(), "CORALMAP", 8);
    const uint32_t version = 1;
    const int64_t created = 1700000000;
    std::memcpy(h.data() + 8, &version, 4);
    std::memcpy(h.data() + 12, &dim, 4);
    std::memcpy(h.data() + 16, &count, 8);
    std::memcpy(h.data() + 24, &created, 8);
    std::memcpy(h.data() + 32, &file_size, 8);
    return h;
}

// A file of `size` bytes holding `head` and then a hole (no disk used); false if refused.
bool MakeSparseFile(const std::string& path, const std::vector<char>& head, uint64_t size) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return false;
    const bool ok = ::ftruncate(fd, static_cast<off_t>(size)) == 0 &&
                    (head.empty() || ::pwrite(fd, head.data(), head.size(), 0) ==
                                         static_cast<ssize_t>(head.size()));
    ::close(fd);
    if (!ok) std::remove(path.c_str());
    return ok;
}

class PlaceMapTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("coral_placemap_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
        path_ = (dir_ / "ref.map").string();
    }
    void TearDown() override { fs::remove_all(dir_); }

    std::vector<char> ReadBytes() const {
        std::ifstream in(path_, std::ios::binary);
        return {std::istreambuf_iterator<char>(in), {}};
    }
    void WriteBytes(const std::vector<char>& b) const {
        std::ofstream out(path_, std::ios::binary | std::ios::trunc);
        out.write(b.data(), static_cast<std::streamsize>(b.size()));
    }
    std::vector<fs::path> TempFiles() const {
        std::vector<fs::path> out;
        for (const auto& e : fs::directory_iterator(dir_))
            if (e.path().filename().string().find(".tmp.") != std::string::npos)
                out.push_back(e.path());
        return out;
    }

    fs::path dir_;
    std::string path_;
};

TEST_F(PlaceMapTest, RoundTripKeepsEveryField) {
    const PlaceMap map = MakeMap(57, 256, 1);
    ASSERT_TRUE(SavePlaceMap(map, path_).ok());
    auto loaded = LoadPlaceMap(path_, 256);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    ExpectSameMap(map, *loaded);
    EXPECT_TRUE(TempFiles().empty());
}

// A format-1 file (no geometry window, no per-place geometry) as the previous build wrote it.
std::vector<char> VersionOneFile(const PlaceMap& map) {
    std::vector<char> b =
        MapHeader(static_cast<uint32_t>(map.descriptor_dim), map.places.size(), 0);
    const uint16_t n = static_cast<uint16_t>(map.model_fingerprint.size());
    std::memcpy(b.data() + 40, &n, 2);
    b.insert(b.end(), map.model_fingerprint.begin(), map.model_fingerprint.end());
    auto put = [&b](const void* v, size_t len) {
        b.insert(b.end(), static_cast<const char*>(v), static_cast<const char*>(v) + len);
    };
    for (const Place& p : map.places) {
        put(p.descriptor.data(), 4 * p.descriptor.size());
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) {
                const double v = p.T_world_lidar.matrix()(r, c);
                put(&v, 8);
            }
        const int32_t frame = p.frame;
        const int64_t stamp = p.stamp;
        put(&frame, 4);
        put(&stamp, 8);
        for (const std::string* str : {&p.run, &p.condition}) {
            const uint16_t len = static_cast<uint16_t>(str->size());
            put(&len, 2);
            put(str->data(), str->size());
        }
    }
    const uint64_t size = b.size() + 4;
    std::memcpy(b.data() + 24, &map.created_unix_s, 8);
    std::memcpy(b.data() + 32, &size, 8);
    const uint32_t crc = Crc32c(b.data(), b.size());
    put(&crc, 4);
    return b;
}

TEST_F(PlaceMapTest, VersionOneFilesStillLoadWithoutGeometry) {
    PlaceMap map = MakeMap(7, 32, 8);
    for (Place& p : map.places) p.geometry.clear();
    WriteBytes(VersionOneFile(map));
    auto loaded = LoadPlaceMap(path_, 32);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_EQ(loaded->format_version, 1u);
    EXPECT_EQ(loaded->geometry_window.rows, 0);
    map.geometry_window = GeometryWindow{};
    ExpectSameMap(map, *loaded);
    // Saved again, it becomes a current-format file with the same content.
    ASSERT_TRUE(SavePlaceMap(*loaded, path_).ok());
    auto again = LoadPlaceMap(path_, 32);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(again->format_version, kPlaceMapFormatVersion);
    ExpectSameMap(map, *again);
}

TEST_F(PlaceMapTest, VersionTwoFilesLoadWithHighestCellGeometry) {
    const PlaceMap map = MakeMap(5, 16, 3);
    ASSERT_TRUE(SavePlaceMap(map, path_).ok());
    // A format-2 file is a format-3 one without the window's sampling byte.
    std::vector<char> b = ReadBytes();
    b.erase(b.begin() + static_cast<long>(40 + 2 + map.model_fingerprint.size() + 29));
    b.resize(b.size() - 4);  // the CRC
    const uint32_t version = 2;
    std::memcpy(b.data() + 8, &version, 4);
    const uint64_t size = b.size() + 4;
    std::memcpy(b.data() + 32, &size, 8);
    const uint32_t crc = Crc32c(b.data(), b.size());
    b.insert(b.end(), reinterpret_cast<const char*>(&crc), reinterpret_cast<const char*>(&crc) + 4);
    WriteBytes(b);
    auto loaded = LoadPlaceMap(path_, 16);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_EQ(loaded->format_version, 2u);
    EXPECT_EQ(loaded->geometry_window.sampling, GeometrySampling::kHighest);
    PlaceMap expected = map;
    expected.geometry_window.sampling = GeometrySampling::kHighest;
    ExpectSameMap(expected, *loaded);

    // An unknown sampling byte in a current file is refused by name.
    ASSERT_TRUE(SavePlaceMap(map, path_).ok());
    std::vector<char> bytes = ReadBytes();
    const uint8_t bad = 7;
    Patch(bytes, 40 + 2 + map.model_fingerprint.size() + 29, &bad, 1);
    WriteBytes(bytes);
    auto refused = LoadPlaceMap(path_);
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.status().message().find("geometry sampling"), std::string::npos)
        << refused.status().message();
}

TEST_F(PlaceMapTest, BadGeometryIsRefused) {
    PlaceMap map = MakeMap(4, 16, 9);
    map.geometry_window = GeometryWindow{};  // geometry but no window
    EXPECT_NE(SavePlaceMap(map, path_).message().find("geometry window"), std::string::npos);
    map = MakeMap(4, 16, 9);
    map.places[1].geometry.assign(kMaxPlaceGeometryBytes + 1, 0);
    EXPECT_NE(SavePlaceMap(map, path_).message().find("bytes of geometry"), std::string::npos);
    // A stored length beyond the cap is refused before reading it.
    map = MakeMap(4, 16, 9);
    ASSERT_TRUE(SavePlaceMap(map, path_).ok());
    std::vector<char> bytes = ReadBytes();
    const size_t at = PlaceOffset(map, 2) + 4 * 16 + 12 * 8 + 4 + 8 + 2 + map.places[2].run.size() +
                      2 + map.places[2].condition.size();
    const uint32_t huge = kMaxPlaceGeometryBytes + 1;
    Patch(bytes, at, &huge, 4);
    WriteBytes(bytes);
    auto loaded = LoadPlaceMap(path_);
    ASSERT_FALSE(loaded.ok());
    EXPECT_NE(loaded.status().message().find("place 2 declares"), std::string::npos)
        << loaded.status().message();
}

TEST_F(PlaceMapTest, EmptyMapRoundTrips) {
    PlaceMap map;
    map.descriptor_dim = 64;
    ASSERT_TRUE(SavePlaceMap(map, path_).ok());
    auto loaded = LoadPlaceMap(path_);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    ExpectSameMap(map, *loaded);
}

// A flipped byte anywhere is rejected; the message says what kind of damage it found.
TEST_F(PlaceMapTest, FlippedByteIsRejectedEverywhere) {
    ASSERT_TRUE(SavePlaceMap(MakeMap(20, 32, 2), path_).ok());
    const std::vector<char> good = ReadBytes();
    struct Case {
        size_t offset;
        const char* expect;
    };
    const std::vector<Case> cases = {{0, "magic"},
                                     {8, "version"},
                                     {good.size() / 2, "checksum"},
                                     {good.size() - 1, "checksum"},
                                     {60, "checksum"}};
    for (const Case& c : cases) {
        std::vector<char> bad = good;
        bad[c.offset] ^= 0x10;
        WriteBytes(bad);
        auto loaded = LoadPlaceMap(path_);
        ASSERT_FALSE(loaded.ok()) << "offset " << c.offset;
        EXPECT_EQ(loaded.status().code(), StatusCode::kBadInput);
        EXPECT_NE(loaded.status().message().find(c.expect), std::string::npos)
            << "offset " << c.offset << ": " << loaded.status().message();
        EXPECT_NE(loaded.status().message().find(path_), std::string::npos);
    }
}

TEST_F(PlaceMapTest, TruncatedFileIsRejected) {
    ASSERT_TRUE(SavePlaceMap(MakeMap(20, 32, 3), path_).ok());
    const std::vector<char> good = ReadBytes();
    for (size_t keep : {size_t(0), size_t(10), good.size() / 2, good.size() - 1}) {
        WriteBytes(std::vector<char>(good.begin(), good.begin() + keep));
        auto loaded = LoadPlaceMap(path_);
        ASSERT_FALSE(loaded.ok()) << "kept " << keep;
        EXPECT_NE(loaded.status().message().find("truncated"), std::string::npos)
            << loaded.status().message();
    }
}

TEST_F(PlaceMapTest, WrongDimensionIsRejected) {
    ASSERT_TRUE(SavePlaceMap(MakeMap(5, 128, 4), path_).ok());
    auto loaded = LoadPlaceMap(path_, 256);
    ASSERT_FALSE(loaded.ok());
    EXPECT_NE(loaded.status().message().find("dimension 128"), std::string::npos)
        << loaded.status().message();
    EXPECT_NE(loaded.status().message().find("256"), std::string::npos);
    EXPECT_TRUE(LoadPlaceMap(path_, 128).ok());

    PlaceMap bad = MakeMap(3, 16, 5);
    bad.places[1].descriptor.pop_back();
    const Status s = SavePlaceMap(bad, path_);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find("place 1 has a 15-D descriptor"), std::string::npos) << s.message();
    EXPECT_TRUE(LoadPlaceMap(path_, 128).ok());  // the failed save left the old map alone
}

TEST_F(PlaceMapTest, MissingFileIsNotFound) {
    auto loaded = LoadPlaceMap(path_ + ".nope");
    ASSERT_FALSE(loaded.ok());
    EXPECT_EQ(loaded.status().code(), StatusCode::kNotFound);
}

// A writer that fails after its temp file is written (never commits) leaves the old file.
TEST_F(PlaceMapTest, AbandonedWriteLeavesOldFileIntact) {
    const PlaceMap old_map = MakeMap(10, 32, 6);
    ASSERT_TRUE(SavePlaceMap(old_map, path_).ok());
    {
        AtomicFileWriter w;
        ASSERT_TRUE(w.Open(path_).ok());
        const std::vector<char> junk(3 << 20, 'x');
        ASSERT_TRUE(w.Write(junk.data(), junk.size()).ok());
        EXPECT_TRUE(fs::exists(w.temp_path()));
    }  // destroyed without Commit, as on an error path
    EXPECT_TRUE(TempFiles().empty());
    auto loaded = LoadPlaceMap(path_);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    ExpectSameMap(old_map, *loaded);
}

// A process killed (SIGKILL) in the middle of writing a new map never damages the old one.
TEST_F(PlaceMapTest, KilledWriterLeavesOldFileIntact) {
    const PlaceMap old_map = MakeMap(10, 32, 7);
    ASSERT_TRUE(SavePlaceMap(old_map, path_).ok());
    const PlaceMap big = MakeMap(30000, 256, 8);  // ~33 MB: takes a while to write
    bool killed_mid_write = false;
    for (int attempt = 0; attempt < 5 && !killed_mid_write; ++attempt) {
        const pid_t child = ::fork();
        ASSERT_GE(child, 0);
        if (child == 0) {
            SavePlaceMap(big, path_);
            ::_exit(0);
        }
        // Wait (predicate with timeout) until the temp file holds data, then kill the writer.
        const std::string temp = path_ + ".tmp." + std::to_string(child);
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        std::error_code ec;
        while (std::chrono::steady_clock::now() < deadline &&
               !(fs::exists(temp, ec) && fs::file_size(temp, ec) > 0)) {
            int status = 0;
            if (::waitpid(child, &status, WNOHANG) == child) break;
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
        ::kill(child, SIGKILL);
        ::waitpid(child, nullptr, 0);
        killed_mid_write = fs::exists(temp, ec);
        auto loaded = LoadPlaceMap(path_);
        ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
        if (killed_mid_write) {
            ExpectSameMap(old_map, *loaded);
            fs::remove(temp, ec);
        } else {
            ExpectSameMap(big, *loaded);  // the write finished first: the new map, whole
            ASSERT_TRUE(SavePlaceMap(old_map, path_).ok());
        }
    }
    EXPECT_TRUE(killed_mid_write) << "every write finished before the kill; nothing was tested";
}

// A sparse 1 TB file with a valid header (its declared size matches) is refused by the cap after
// reading only the header; the message names the size and the cap.
TEST_F(PlaceMapTest, SparseTerabyteMapIsRefusedByTheCap) {
    if (!MakeSparseFile(path_, MapHeader(256, 1000, kTerabyte), kTerabyte))
        GTEST_SKIP() << "this filesystem refuses a 1 TB sparse file";
    auto loaded = LoadPlaceMap(path_);
    ASSERT_FALSE(loaded.ok());
    EXPECT_EQ(loaded.status().code(), StatusCode::kBadInput);
    const std::string& m = loaded.status().message();
    EXPECT_NE(m.find(path_), std::string::npos) << m;
    EXPECT_NE(m.find(std::to_string(kTerabyte)), std::string::npos) << m;
    EXPECT_NE(m.find("exceeds the limit of " + std::to_string(kDefaultMaxMapBytes) + " bytes"),
              std::string::npos)
        << m;
}

// With a cap above the file (2 TB) every header check passes and the loader must read the file:
// the cap is the defence, which is why it must stay below memory. What the loader must still do
// is fail with a status, not std::bad_alloc: checked in a child whose address space is limited.
// The loader streams the file (it never holds it whole), so memory runs out only for the places
// themselves: a map of about 100 MB loaded with 48 MB of address space to spare.
TEST_F(PlaceMapTest, OutOfMemoryWhileLoadingIsAStatus) {
#ifdef __SANITIZE_ADDRESS__
    GTEST_SKIP() << "RLIMIT_AS does not limit AddressSanitizer's allocator (it maps from its own "
                    "reserved range), so no allocation fails here";
#endif
    // Written by a child, so that this process's heap (which the loading child inherits) has
    // not held the places.
    const pid_t writer = ::fork();
    ASSERT_GE(writer, 0);
    if (writer == 0) {
        PlaceMap map = MakeMap(20000, 256, 5);
        map.geometry_window = {8, 8, 0.5, false, -2.0, 8.0, GeometrySampling::kMean};
        for (Place& p : map.places) p.geometry.assign(4000, 7);
        ::_exit(SavePlaceMap(map, path_).ok() ? 0 : 1);
    }
    int written = 0;
    ASSERT_EQ(::waitpid(writer, &written, 0), writer);
    ASSERT_TRUE(WIFEXITED(written) && WEXITSTATUS(written) == 0);
    long pages = 0;
    std::ifstream("/proc/self/statm") >> pages;
    ASSERT_GT(pages, 0);
    const rlim_t limit = static_cast<rlim_t>(pages) * ::sysconf(_SC_PAGESIZE) + (48ull << 20);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        // The child must never return into gtest: an escaping exception would run the rest of
        // the suite in it.
        try {
            const rlimit rl{limit, limit};
            if (::setrlimit(RLIMIT_AS, &rl) != 0) ::_exit(3);
            auto loaded = LoadPlaceMap(path_, 0, kDefaultMaxMapBytes);
            if (loaded.ok()) ::_exit(1);
            const bool named = loaded.status().code() == StatusCode::kBadInput &&
                               loaded.status().message().find("memory") != std::string::npos &&
                               loaded.status().message().find(path_) != std::string::npos;
            ::_exit(named ? 0 : 2);
        } catch (...) {
            ::_exit(4);
        }
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status)) << "the loader died (signal " << WTERMSIG(status) << ")";
    EXPECT_EQ(WEXITSTATUS(status), 0)
        << "1: loaded; 2: status without 'memory' and the path; 3: setrlimit failed; "
           "4: the loader threw (std::bad_alloc)";
}

// A sparse 1 TB file of zeros: refused by its magic, whatever the cap, without allocating 1 TB.
TEST_F(PlaceMapTest, SparseTerabyteGarbageIsRefusedByItsMagic) {
    if (!MakeSparseFile(path_, {}, kTerabyte))
        GTEST_SKIP() << "this filesystem refuses a 1 TB sparse file";
    for (uint64_t cap : {kDefaultMaxMapBytes, 2 * kTerabyte}) {
        auto loaded = LoadPlaceMap(path_, 0, cap);
        ASSERT_FALSE(loaded.ok());
        EXPECT_EQ(loaded.status().code(), StatusCode::kBadInput);
        EXPECT_NE(loaded.status().message().find("bad magic"), std::string::npos)
            << loaded.status().message();
    }
}

TEST_F(PlaceMapTest, MapLargerThanTheCapIsRefusedNamingTheCap) {
    ASSERT_TRUE(SavePlaceMap(MakeMap(20, 32, 9), path_).ok());
    const uint64_t size = fs::file_size(path_);
    auto loaded = LoadPlaceMap(path_, 32, size - 1);
    ASSERT_FALSE(loaded.ok());
    EXPECT_EQ(loaded.status().code(), StatusCode::kBadInput);
    const std::string& m = loaded.status().message();
    EXPECT_NE(m.find(std::to_string(size) + " bytes"), std::string::npos) << m;
    EXPECT_NE(m.find("exceeds the limit of " + std::to_string(size - 1) + " bytes"),
              std::string::npos)
        << m;
    EXPECT_TRUE(LoadPlaceMap(path_, 32, size).ok());
}

// A correctly checksummed file whose place 3 holds a NaN: refused by the loader, as by the saver.
TEST_F(PlaceMapTest, NonFiniteDescriptorInFileIsRejected) {
    const PlaceMap map = MakeMap(6, 32, 10);
    ASSERT_TRUE(SavePlaceMap(map, path_).ok());
    std::vector<char> bytes = ReadBytes();
    const float nan = std::nanf("");
    Patch(bytes, PlaceOffset(map, 3) + 5 * sizeof(float), &nan, sizeof(nan));
    WriteBytes(bytes);
    auto loaded = LoadPlaceMap(path_);
    ASSERT_FALSE(loaded.ok());
    EXPECT_EQ(loaded.status().code(), StatusCode::kBadInput);
    const std::string& m = loaded.status().message();
    EXPECT_NE(m.find("place 3"), std::string::npos) << m;
    EXPECT_NE(m.find("non-finite"), std::string::npos) << m;
    EXPECT_NE(m.find(path_), std::string::npos) << m;

    const float inf = INFINITY;
    bytes = ReadBytes();
    Patch(bytes, PlaceOffset(map, 3) + 5 * sizeof(float), &inf, sizeof(inf));
    WriteBytes(bytes);
    EXPECT_NE(LoadPlaceMap(path_).status().message().find("non-finite"), std::string::npos);
}

// Poses in the file: a scaled rotation, a reflection and a NaN translation are all refused.
TEST_F(PlaceMapTest, InvalidPoseInFileIsRejected) {
    const PlaceMap map = MakeMap(6, 32, 11);
    ASSERT_TRUE(SavePlaceMap(map, path_).ok());
    const std::vector<char> good = ReadBytes();
    const size_t pose_at = PlaceOffset(map, 4) + 32 * sizeof(float);  // f64[12], row-major 3x4
    using Pose34 = Eigen::Matrix<double, 3, 4>;
    struct Case {
        const char* what;
        std::function<void(Pose34&)> edit;
        const char* expect;
    };
    const std::vector<Case> cases = {
        {"scaled", [](Pose34& m) { m.leftCols<3>() *= 1.01; }, "not orthonormal"},
        {"reflected", [](Pose34& m) { m.row(2) *= -1.0; }, "determinant"},
        {"nan translation", [](Pose34& m) { m(1, 3) = std::nan(""); }, "non-finite pose"},
    };
    for (const Case& c : cases) {
        Eigen::Matrix<double, 3, 4, Eigen::RowMajor> pose;
        std::memcpy(pose.data(), good.data() + pose_at, sizeof(double) * 12);
        Pose34 edited = pose;
        c.edit(edited);
        pose = edited;
        std::vector<char> bad = good;
        Patch(bad, pose_at, pose.data(), sizeof(double) * 12);
        WriteBytes(bad);
        auto loaded = LoadPlaceMap(path_);
        ASSERT_FALSE(loaded.ok()) << c.what;
        EXPECT_EQ(loaded.status().code(), StatusCode::kBadInput) << c.what;
        const std::string& m = loaded.status().message();
        EXPECT_NE(m.find("place 4"), std::string::npos) << c.what << ": " << m;
        EXPECT_NE(m.find(c.expect), std::string::npos) << c.what << ": " << m;
    }
}

TEST_F(PlaceMapTest, SaveRejectsInvalidPosesAndKeepsTheOldFile) {
    const PlaceMap old_map = MakeMap(4, 16, 12);
    ASSERT_TRUE(SavePlaceMap(old_map, path_).ok());
    PlaceMap scaled = MakeMap(5, 16, 13);
    scaled.places[2].T_world_lidar.linear() *= 1.1;
    Status s = SavePlaceMap(scaled, path_);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.code(), StatusCode::kBadInput);
    EXPECT_NE(s.message().find("place 2"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("not orthonormal"), std::string::npos) << s.message();

    PlaceMap reflected = MakeMap(5, 16, 14);
    reflected.places[1].T_world_lidar.linear() = Eigen::Vector3d(1, 1, -1).asDiagonal();
    s = SavePlaceMap(reflected, path_);
    EXPECT_NE(s.message().find("place 1"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("determinant"), std::string::npos) << s.message();

    PlaceMap nan_descriptor = MakeMap(5, 16, 15);
    nan_descriptor.places[0].descriptor[7] = std::nanf("");
    s = SavePlaceMap(nan_descriptor, path_);
    EXPECT_NE(s.message().find("place 0 has a non-finite descriptor"), std::string::npos)
        << s.message();

    // Rounding well inside the tolerance is a valid pose.
    PlaceMap rounded = MakeMap(5, 16, 16);
    rounded.places[3].T_world_lidar.matrix()(0, 0) += 1e-9;
    EXPECT_TRUE(ValidatePlace(rounded.places[3], 16, 3).ok());

    auto loaded = LoadPlaceMap(path_, 16);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    ExpectSameMap(old_map, *loaded);
    EXPECT_TRUE(TempFiles().empty());
}

}  // namespace
