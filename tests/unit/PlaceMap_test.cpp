// Reference map file: round trip, corruption / truncation / dimension errors, atomic writes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "common/map/AtomicFile.hpp"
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
        map.places.push_back(std::move(p));
    }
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
    }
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

}  // namespace
