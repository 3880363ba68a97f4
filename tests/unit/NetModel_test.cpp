// Output shapes and unit norm for every fusion variant; DescriptorModel::Embed preprocessing.
#include <gtest/gtest.h>

#include "common/net/BenchInput.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/DescriptorModel.hpp"
#include "common/net/NetYaml.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

class NetVariantTest : public ::testing::TestWithParam<FusionVariant> {};

TEST_P(NetVariantTest, ShapeAndUnitNorm) {
    const NetConfig c = test::TinyNetConfig(GetParam());
    torch::manual_seed(3);
    net::CoralVlad model(c);
    model->eval();
    torch::NoGradGuard guard;
    const torch::Tensor d = model->forward(net::RandomInput(c, 3, 7));
    ASSERT_EQ(d.dim(), 2);
    EXPECT_EQ(d.size(0), 3);
    EXPECT_EQ(d.size(1), c.descriptor_dim);
    const torch::Tensor norms = d.norm(2, 1);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(norms[i].item<float>(), 1.0f, 1e-5);
    // Different inputs give different descriptors.
    EXPECT_GT((d[0] - d[1]).norm().item<float>(), 1e-4);
}

TEST_P(NetVariantTest, ModalitiesMatter) {
    // Fused variants react to the image and to the elevation; single-modality ones to theirs only.
    const NetConfig c = test::TinyNetConfig(GetParam());
    torch::manual_seed(4);
    net::CoralVlad model(c);
    model->eval();
    torch::NoGradGuard guard;
    net::NetInput a = net::RandomInput(c, 1, 1), b = a;
    b.image = torch::randn_like(a.image);
    net::NetInput e = a;
    e.elevation = torch::rand_like(a.elevation);
    const torch::Tensor da = model->forward(a), db = model->forward(b), de = model->forward(e);
    const float image_effect = (da - db).norm().item<float>();
    const float elevation_effect = (da - de).norm().item<float>();
    if (UsesVision(c.variant))
        EXPECT_GT(image_effect, 1e-5);
    else
        EXPECT_EQ(image_effect, 0.f);
    if (UsesStructure(c.variant))
        EXPECT_GT(elevation_effect, 1e-5);
    else
        EXPECT_EQ(elevation_effect, 0.f);
}

INSTANTIATE_TEST_SUITE_P(Variants, NetVariantTest,
                         ::testing::Values(FusionVariant::kConFour, FusionVariant::kSumFour,
                                           FusionVariant::kConFirst, FusionVariant::kSumFirst,
                                           FusionVariant::kEleOnly, FusionVariant::kVisOnly),
                         test::VariantTestName());

TEST(NetModel, PresetsValidateAndRoundTripThroughYaml) {
    for (const char* name : {"paper", "lite"}) {
        Result<NetConfig> c = NetPreset(name);
        ASSERT_TRUE(c.ok());
        EXPECT_TRUE(Validate(c.value()).ok());
        Result<NetConfig> back = NetConfigFromYamlText(NetConfigToYamlText(c.value()));
        ASSERT_TRUE(back.ok()) << back.status().ToString();
        EXPECT_EQ(NetConfigToYamlText(back.value()), NetConfigToYamlText(c.value()));
    }
    EXPECT_FALSE(NetPreset("huge").ok());
    Result<NetConfig> typo = NetConfigFromYamlText("model: {preset: lite, netvlad_cluster: 8}");
    ASSERT_FALSE(typo.ok());
    EXPECT_NE(typo.status().message().find("netvlad_cluster"), std::string::npos);
    Result<NetConfig> bad = NetConfigFromYamlText("model: {preset: lite, variant: con-five}");
    EXPECT_FALSE(bad.ok());
    Result<NetConfig> override_ =
        NetConfigFromYamlText("model: {preset: lite, variant: sum-first, netvlad_clusters: 8}");
    ASSERT_TRUE(override_.ok());
    EXPECT_EQ(override_->variant, FusionVariant::kSumFirst);
    EXPECT_EQ(override_->netvlad_clusters, 8);
    EXPECT_EQ(override_->image_width, 64);  // from the lite preset
}

TEST(NetModel, EmbedPreprocessesObservations) {
    const NetConfig c = test::TinyNetConfig();
    Result<std::shared_ptr<DescriptorModel>> m =
        DescriptorModel::CreateUntrained(NetConfigToYamlText(c), 5);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    const PlaceObservation a = test::TinyObservation(c, 1), b = test::TinyObservation(c, 2),
                           none = test::TinyObservation(c, 3, false);
    Result<std::vector<Descriptor>> d = m.value()->Embed({&a, &b, &none});
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    ASSERT_EQ(d->size(), 3u);
    for (const Descriptor& x : d.value()) {
        ASSERT_EQ(x.size(), static_cast<size_t>(c.descriptor_dim));
        double n = 0;
        for (float v : x) n += v * v;
        EXPECT_NEAR(n, 1.0, 1e-5);
    }
    // Batched and single calls agree (eval mode: batch norm uses running statistics).
    Result<std::vector<Descriptor>> single = m.value()->Embed({&b});
    ASSERT_TRUE(single.ok());
    for (size_t i = 0; i < single->at(0).size(); ++i)
        EXPECT_NEAR(single->at(0)[i], d->at(1)[i], 1e-5);
    EXPECT_EQ(m.value()->info().descriptor_dim, c.descriptor_dim);
    EXPECT_EQ(m.value()->info().fingerprint.size(), 16u);

    PlaceObservation wrong = a;
    wrong.elevation.grey = cv::Mat::zeros(80, 80, CV_8UC1);
    Result<std::vector<Descriptor>> bad = m.value()->Embed({&a, &wrong});
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.status().code(), StatusCode::kBadInput);
    EXPECT_NE(bad.status().message().find("observation 1"), std::string::npos);
    PlaceObservation short_grid = a;
    short_grid.projection.grid_xy.resize(10);
    EXPECT_FALSE(m.value()->Embed({&short_grid}).ok());
}

}  // namespace
}  // namespace coral
