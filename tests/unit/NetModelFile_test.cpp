// The one-file model format: round trip, calibration update, and clear errors for corrupt,
// truncated and mismatched files.
#include <gtest/gtest.h>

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
    ASSERT_TRUE(WriteModelCalibration(path_, 0.7, 12.5, 0.9).ok());
    auto calibrated = DescriptorModel::Load(path_);
    ASSERT_TRUE(calibrated.ok());
    EXPECT_DOUBLE_EQ(calibrated.value()->info().accept_distance, 0.7);
    EXPECT_DOUBLE_EQ(calibrated.value()->info().confidence_scale, 12.5);
    EXPECT_DOUBLE_EQ(calibrated.value()->info().confidence_centre, 0.9);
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
    v1.erase(centre_at, 8);
    const uint32_t version = 1;
    const uint64_t total = v1.size();
    std::memcpy(v1.data() + 8, &version, 4);
    std::memcpy(v1.data() + 12, &total, 8);
    const uint64_t sum = net::Fnv1a64(v1.data(), v1.size() - 8);
    std::memcpy(v1.data() + v1.size() - 8, &sum, 8);
    Write(v1);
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

}  // namespace
}  // namespace coral
