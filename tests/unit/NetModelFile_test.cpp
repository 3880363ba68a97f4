// The one-file model format: round trip, calibration update, and clear errors for corrupt,
// truncated, oversize and mismatched files; atomic saves that leave no temp files behind.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/net/DescriptorModel.hpp"
#include "common/net/ModelFile.hpp"
#include "common/net/NetYaml.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {
namespace fs = std::filesystem;

class NetModelFileTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("coral_netfile_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
        path_ = (dir_ / "model.coral").string();
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string Bytes() {
        std::ifstream in(path_, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), {});
    }
    void Write(const std::string& bytes) {
        std::ofstream out(path_, std::ios::binary | std::ios::trunc);
        out << bytes;
    }
    fs::path dir_;
    std::string path_;
};

TEST_F(NetModelFileTest, RoundTripKeepsDescriptorsAndFingerprint) {
    NetConfig c = test::TinyNetConfig();
    c.elevation_cell_size_m = 0.4;  // the elevation window travels with the model
    c.elevation_forward = false;
    auto made = DescriptorModel::CreateUntrained(NetConfigToYamlText(c), 9);
    ASSERT_TRUE(made.ok());
    ASSERT_TRUE(made.value()->Save(path_).ok());
    auto loaded = DescriptorModel::Load(path_);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_EQ(loaded.value()->info().fingerprint, made.value()->info().fingerprint);
    EXPECT_EQ(loaded.value()->info().variant, "con-four");
    EXPECT_DOUBLE_EQ(loaded.value()->info().elevation_cell_size_m, 0.4);
    EXPECT_FALSE(loaded.value()->info().elevation_forward);
    const PlaceObservation o = test::TinyObservation(c, 4);
    auto a = made.value()->Embed({&o});
    auto b = loaded.value()->Embed({&o});
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->at(0), b->at(0));  // bit-identical weights

    // Calibration fields change, fingerprint stays.
    ASSERT_TRUE(WriteModelCalibration(path_, 0.7, 12.5, 0.9, 0.42).ok());
    auto calibrated = DescriptorModel::Load(path_);
    ASSERT_TRUE(calibrated.ok());
    EXPECT_DOUBLE_EQ(calibrated.value()->info().accept_distance, 0.7);
    EXPECT_DOUBLE_EQ(calibrated.value()->info().confidence_scale, 12.5);
    EXPECT_DOUBLE_EQ(calibrated.value()->info().confidence_centre, 0.9);
    EXPECT_DOUBLE_EQ(calibrated.value()->info().verify_min_score, 0.42);
    EXPECT_EQ(calibrated.value()->info().fingerprint, made.value()->info().fingerprint);

    // A version 1 file (no confidence centre) still loads, centred on its accept distance.
    std::string v1 = Bytes();
    auto u64_at = [&](size_t pos) {
        uint64_t v = 0;
        std::memcpy(&v, v1.data() + pos, 8);
        return v;
    };
    const size_t config_at = 8 + 4 + 8;
    const size_t notes_at = config_at + 8 + u64_at(config_at);
    const size_t centre_at = notes_at + 8 + u64_at(notes_at) + 16;
    auto as_version = [](std::string b, uint32_t version) {
        const uint64_t total = b.size();
        std::memcpy(b.data() + 8, &version, 4);
        std::memcpy(b.data() + 12, &total, 8);
        const uint64_t sum = net::Fnv1a64(b.data(), b.size() - 8);
        std::memcpy(b.data() + b.size() - 8, &sum, 8);
        return b;
    };
    // Version 2: no verification threshold (uncalibrated).
    std::string v2 = v1;
    v2.erase(centre_at + 8, 8);
    Write(as_version(v2, 2));
    auto two = DescriptorModel::Load(path_);
    ASSERT_TRUE(two.ok()) << two.status().ToString();
    EXPECT_DOUBLE_EQ(two.value()->info().confidence_centre, 0.9);
    EXPECT_DOUBLE_EQ(two.value()->info().verify_min_score, 0.0);
    v1.erase(centre_at, 16);
    Write(as_version(v1, 1));
    auto old = DescriptorModel::Load(path_);
    ASSERT_TRUE(old.ok()) << old.status().ToString();
    EXPECT_DOUBLE_EQ(old.value()->info().accept_distance, 0.7);
    EXPECT_DOUBLE_EQ(old.value()->info().confidence_scale, 12.5);
    EXPECT_DOUBLE_EQ(old.value()->info().confidence_centre, 0.7);
    EXPECT_EQ(old.value()->info().fingerprint, made.value()->info().fingerprint);

    // A differently seeded model has another fingerprint.
    auto other = DescriptorModel::CreateUntrained(NetConfigToYamlText(c), 10);
    EXPECT_NE(other.value()->info().fingerprint, made.value()->info().fingerprint);
}

TEST_F(NetModelFileTest, CorruptTruncatedAndMismatchedFilesAreRejected) {
    const NetConfig c = test::TinyNetConfig();
    auto made = DescriptorModel::CreateUntrained(NetConfigToYamlText(c), 9);
    ASSERT_TRUE(made->get()->Save(path_).ok());
    const std::string good = Bytes();

    std::string flipped = good;
    flipped[flipped.size() / 2] ^= 0x10;
    Write(flipped);
    auto r = DescriptorModel::Load(path_);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("checksum"), std::string::npos) << r.status().message();

    Write(good.substr(0, good.size() - 100));
    r = DescriptorModel::Load(path_);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("truncated"), std::string::npos) << r.status().message();

    Write("not a model");
    r = DescriptorModel::Load(path_);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("not a CORAL model"), std::string::npos);

    // Weights of one config under another config (valid checksum and fingerprint).
    torch::manual_seed(1);
    net::CoralVlad small(c);
    NetConfig wider = c;
    wider.netvlad_clusters = 8;
    Write(net::EncodeParts(NetConfigToYamlText(wider), net::SerializeWeights(small), ModelInfo{}));
    r = DescriptorModel::Load(path_);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("shape"), std::string::npos) << r.status().message();
    NetConfig other_variant = c;
    other_variant.variant = FusionVariant::kEleOnly;
    Write(net::EncodeParts(NetConfigToYamlText(other_variant), net::SerializeWeights(small),
                           ModelInfo{}));
    r = DescriptorModel::Load(path_);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("disagree"), std::string::npos) << r.status().message();

    EXPECT_EQ(DescriptorModel::Load((dir_ / "missing").string()).status().code(),
              StatusCode::kNotFound);
}

// A header whose declared total leaves no room for the sections (the checksum would overlap the
// header and the section reader would start past its end): refused by the minimum length.
TEST_F(NetModelFileTest, DeclaredTotalBelowTheSmallestFileIsRejected) {
    const size_t header = 8 + 4 + 8;
    for (uint32_t version : {1u, 2u, 3u}) {
        const size_t min_total = header + 3 * 8 + (version + 1) * 8 + 16 + 8;
        for (uint64_t total = header; total < min_total; ++total) {
            std::string bytes(total, '\0');
            std::memcpy(bytes.data(), "CORALNN1", 8);
            std::memcpy(bytes.data() + 8, &version, 4);
            std::memcpy(bytes.data() + 12, &total, 8);
            if (total >= header + 8) {  // a valid checksum where the header says it is
                const uint64_t sum = net::Fnv1a64(bytes.data(), total - 8);
                std::memcpy(bytes.data() + total - 8, &sum, 8);
            }
            auto r = net::DecodeModel(bytes, "crafted");
            ASSERT_FALSE(r.ok()) << "version " << version << ", total " << total;
            EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
            EXPECT_NE(r.status().message().find("at least " + std::to_string(min_total)),
                      std::string::npos)
                << "version " << version << ", total " << total << ": " << r.status().message();
        }
    }
    // The 20-byte file itself, through the file loader.
    std::string bytes(header, '\0');
    const uint32_t version = 2;
    const uint64_t total = header;
    std::memcpy(bytes.data(), "CORALNN1", 8);
    std::memcpy(bytes.data() + 8, &version, 4);
    std::memcpy(bytes.data() + 12, &total, 8);
    Write(bytes);
    auto r = DescriptorModel::Load(path_);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
    EXPECT_NE(r.status().message().find("at least"), std::string::npos) << r.status().message();
}

TEST_F(NetModelFileTest, FileTruncatedAnywhereIsBadInput) {
    auto made = DescriptorModel::CreateUntrained(NetConfigToYamlText(test::TinyNetConfig()), 9);
    ASSERT_TRUE(made.ok());
    ASSERT_TRUE(made.value()->Save(path_).ok());
    const std::string good = Bytes();
    for (size_t keep : {size_t(0), size_t(5), size_t(8), size_t(19), size_t(20), size_t(27),
                        size_t(60), good.size() / 2, good.size() - 8, good.size() - 1}) {
        Write(good.substr(0, keep));
        auto r = net::LoadModelFile(path_);
        ASSERT_FALSE(r.ok()) << "kept " << keep;
        EXPECT_EQ(r.status().code(), StatusCode::kBadInput) << "kept " << keep;
        EXPECT_NE(r.status().message().find(path_), std::string::npos) << r.status().message();
    }
}

// A sparse file over kMaxModelBytes is refused before anything is read or allocated.
TEST_F(NetModelFileTest, FileOverTheSizeLimitIsRefused) {
    const uint64_t size = net::kMaxModelBytes + 1;
    const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    const bool sparse =
        ::ftruncate(fd, static_cast<off_t>(size)) == 0 && ::pwrite(fd, "CORALNN1", 8, 0) == 8;
    ::close(fd);
    if (!sparse) GTEST_SKIP() << "this filesystem refuses a 4 GiB sparse file";
    auto r = net::LoadModelFile(path_);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
    EXPECT_NE(r.status().message().find(std::to_string(size) + " bytes"), std::string::npos)
        << r.status().message();
    EXPECT_NE(r.status().message().find("exceeds the limit of " +
                                        std::to_string(net::kMaxModelBytes) + " bytes"),
              std::string::npos)
        << r.status().message();
    EXPECT_FALSE(WriteModelCalibration(path_, 1, 1, 1).ok());
}

// Saving over an existing model replaces it and leaves no temp file, and removes the temp file a
// killed writer left behind.
TEST_F(NetModelFileTest, SaveReplacesTheFileAndLeavesNoTempFiles) {
    const std::string cfg = NetConfigToYamlText(test::TinyNetConfig());
    auto first = DescriptorModel::CreateUntrained(cfg, 9);
    auto second = DescriptorModel::CreateUntrained(cfg, 10);
    ASSERT_TRUE(first.ok() && second.ok());
    ASSERT_TRUE(first.value()->Save(path_).ok());
    pid_t dead = -1;
    for (pid_t pid = 999999; pid > 900000 && dead < 0; --pid)
        if (::kill(pid, 0) != 0 && errno == ESRCH) dead = pid;
    ASSERT_GT(dead, 0);
    const std::string stale = path_ + ".tmp." + std::to_string(dead);
    std::ofstream(stale) << "half a model";

    ASSERT_TRUE(second.value()->Save(path_).ok());
    auto loaded = DescriptorModel::Load(path_);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_EQ(loaded.value()->info().fingerprint, second.value()->info().fingerprint);
    EXPECT_NE(loaded.value()->info().fingerprint, first.value()->info().fingerprint);
    ASSERT_TRUE(WriteModelCalibration(path_, 0.5, 3.0, 0.6).ok());
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    EXPECT_EQ(names, std::vector<std::string>{"model.coral"});
}

}  // namespace
}  // namespace coral
