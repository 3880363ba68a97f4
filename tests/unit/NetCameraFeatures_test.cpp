// The camera's share of a descriptor made ahead (common/net/CameraFeatures.hpp, issue 15): Embed
// with it gives Embed's descriptor, uses it only for the frame it was made from, and the batch
// around it is unchanged.
#include <gtest/gtest.h>

#include "common/net/CameraFeatures.hpp"
#include "common/net/DescriptorModel.hpp"
#include "common/net/NetYaml.hpp"
#include "common/net/Precision.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

using Features = std::shared_ptr<const CameraFeatures>;

std::shared_ptr<DescriptorModel> Untrained(FusionVariant variant, uint64_t seed = 5) {
    Result<std::shared_ptr<DescriptorModel>> m =
        DescriptorModel::CreateUntrained(NetConfigToYamlText(test::TinyNetConfig(variant)), seed);
    EXPECT_TRUE(m.ok()) << m.status().ToString();
    return m.ok() ? m.value() : nullptr;
}

Features Encode(const DescriptorModel& m, const cv::Mat& frame) {
    Result<Features> f = m.EncodeCamera(frame);
    EXPECT_TRUE(f.ok()) << f.status().ToString();
    return f.ok() ? f.value() : nullptr;
}

std::vector<Descriptor> Embed(const DescriptorModel& m,
                              const std::vector<const PlaceObservation*>& b,
                              const std::vector<Features>& cameras = {}) {
    Result<std::vector<Descriptor>> d = cameras.empty() ? m.Embed(b) : m.Embed(b, cameras);
    EXPECT_TRUE(d.ok()) << d.status().ToString();
    return d.ok() ? d.value() : std::vector<Descriptor>{};
}

class CameraAheadTest : public ::testing::TestWithParam<FusionVariant> {};

TEST_P(CameraAheadTest, GivesEmbedsDescriptorAndIsUsedForItsFrameOnly) {
    const NetConfig c = test::TinyNetConfig(GetParam());
    auto m = Untrained(GetParam());
    ASSERT_TRUE(m);
    const PlaceObservation a = test::TinyObservation(c, 1), b = test::TinyObservation(c, 2);
    const Features fa = Encode(*m, a.image), fb = Encode(*m, b.image);
    ASSERT_TRUE(fa && fb);
    // Alone: the same operations on the same input, so the same bits.
    EXPECT_EQ(Embed(*m, {&a}, {fa}), Embed(*m, {&a}));
    // Another frame's share is not used (the descriptor stays a's).
    EXPECT_EQ(Embed(*m, {&a}, {fb}), Embed(*m, {&a}));

    // It is used: the frame's pixels changed in place after the share was made (the server never
    // does that) leave the descriptor of the pixels it was made from.
    PlaceObservation changed = a;
    changed.image = a.image.clone();
    const Features made = Encode(*m, changed.image);
    const std::vector<Descriptor> before = Embed(*m, {&changed});
    changed.image.setTo(cv::Scalar(0, 0, 0));
    EXPECT_EQ(Embed(*m, {&changed}, {made}), before);
    EXPECT_NE(Embed(*m, {&changed}), before);

    // In a batch: some shares made ahead, one of another frame, one missing, one without a camera.
    const PlaceObservation none = test::TinyObservation(c, 3, false);
    const std::vector<Descriptor> plain = Embed(*m, {&a, &b, &none, &a});
    const std::vector<Descriptor> mixed =
        Embed(*m, {&a, &b, &none, &a}, {fa, fa, nullptr, nullptr});
    ASSERT_EQ(mixed.size(), plain.size());
    for (size_t i = 0; i < plain.size(); ++i)
        for (size_t j = 0; j < plain[i].size(); ++j)
            EXPECT_NEAR(mixed[i][j], plain[i][j], 1e-5) << "observation " << i;
}

INSTANTIATE_TEST_SUITE_P(Variants, CameraAheadTest,
                         ::testing::Values(FusionVariant::kConFour, FusionVariant::kSumFirst,
                                           FusionVariant::kVisOnly),
                         test::VariantTestName());

TEST(CameraAhead, SameBitsInBf16) {
    if (!net::CpuHasAvx512Bf16())
        GTEST_SKIP() << "this CPU has no AVX512-BF16: no bf16 streams to run";
    const NetConfig c = test::TinyNetConfig();
    ModelLoadOptions options;
    options.precision = "bf16";
    Result<std::shared_ptr<DescriptorModel>> m =
        DescriptorModel::CreateUntrained(NetConfigToYamlText(c), 5, options);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    const PlaceObservation a = test::TinyObservation(c, 1), b = test::TinyObservation(c, 2);
    const Features fa = Encode(**m, a.image);
    ASSERT_TRUE(fa);
    EXPECT_EQ(Embed(**m, {&a}, {fa}), Embed(**m, {&a}));
    const std::vector<Descriptor> plain = Embed(**m, {&a, &b});
    const std::vector<Descriptor> mixed = Embed(**m, {&a, &b}, {fa, nullptr});
    ASSERT_EQ(mixed.size(), 2u);
    for (size_t i = 0; i < 2; ++i)
        for (size_t j = 0; j < plain[i].size(); ++j)
            EXPECT_NEAR(mixed[i][j], plain[i][j], 1e-3) << "observation " << i;
}

TEST(CameraAhead, NothingToMakeWithoutACameraStreamOrFrame) {
    const NetConfig c = test::TinyNetConfig(FusionVariant::kEleOnly);
    auto ele = Untrained(FusionVariant::kEleOnly);
    ASSERT_TRUE(ele);
    const PlaceObservation a = test::TinyObservation(c, 1);
    EXPECT_EQ(Encode(*ele, a.image), nullptr);
    EXPECT_EQ(Embed(*ele, {&a}, {nullptr}), Embed(*ele, {&a}));

    auto fused = Untrained(FusionVariant::kConFour);
    ASSERT_TRUE(fused);
    EXPECT_EQ(Encode(*fused, cv::Mat()), nullptr);
    Result<Features> grey = fused->EncodeCamera(cv::Mat::zeros(48, 64, CV_8UC1));
    ASSERT_FALSE(grey.ok());
    EXPECT_EQ(grey.status().code(), StatusCode::kBadInput);
    EXPECT_NE(grey.status().message().find("BGR8"), std::string::npos);
}

TEST(CameraAhead, AnotherModelsShareIsNotUsed) {
    const NetConfig c = test::TinyNetConfig();
    auto m1 = Untrained(FusionVariant::kConFour, 5), m2 = Untrained(FusionVariant::kConFour, 6);
    ASSERT_TRUE(m1 && m2);
    const PlaceObservation a = test::TinyObservation(c, 1);
    EXPECT_EQ(Embed(*m2, {&a}, {Encode(*m1, a.image)}), Embed(*m2, {&a}));
    EXPECT_NE(Embed(*m1, {&a}), Embed(*m2, {&a}));  // the two differ at all
}

}  // namespace
}  // namespace coral
