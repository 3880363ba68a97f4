// Rotation pooling (model.structural_turns): the descriptor of a robot-centred window is exactly
// the same for the window turned by 360/turns degrees (elevation, projection grid and mask turned
// together, as a street driven the other way would give them), while without pooling it is not.
#include <gtest/gtest.h>

#include "common/net/BenchInput.hpp"
#include "common/net/CoralVlad.hpp"
#include "common/net/NetYaml.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

// The input seen by a robot at the same spot turned by quarter_turns x 90 degrees.
net::NetInput Turned(const net::NetInput& in, int64_t quarter_turns) {
    net::NetInput t = in;
    t.elevation = torch::rot90(in.elevation, quarter_turns, {2, 3});
    t.mask = torch::rot90(in.mask, quarter_turns, {2, 3});
    t.grid = torch::rot90(in.grid, quarter_turns, {1, 2});
    return t;
}

float TurnedDistance(FusionVariant variant, int turns, int64_t quarter_turns) {
    NetConfig c = test::TinyNetConfig(variant);
    c.elevation_forward = false;
    c.structural_turns = turns;
    EXPECT_TRUE(Validate(c).ok());
    torch::manual_seed(11);
    net::CoralVlad model(c);
    model->eval();
    torch::NoGradGuard guard;
    const net::NetInput in = net::RandomInput(c, 2, 5);
    const torch::Tensor a = model->forward(in), b = model->forward(Turned(in, quarter_turns));
    return (a - b).norm().item<float>();
}

TEST(NetTurns, TwoTurnsMakeTheDescriptorTheSameForAHalfTurn) {
    for (FusionVariant v :
         {FusionVariant::kConFour, FusionVariant::kSumFirst, FusionVariant::kEleOnly}) {
        EXPECT_GT(TurnedDistance(v, 1, 2), 1e-3) << ToString(v);  // plain network: it differs
        EXPECT_LT(TurnedDistance(v, 2, 2), 1e-5) << ToString(v);
        EXPECT_GT(TurnedDistance(v, 2, 1), 1e-3) << ToString(v);  // a quarter turn still differs
    }
}

TEST(NetTurns, FourTurnsMakeItTheSameForAQuarterTurn) {
    EXPECT_LT(TurnedDistance(FusionVariant::kConFour, 4, 1), 1e-5);
    EXPECT_LT(TurnedDistance(FusionVariant::kConFour, 4, 3), 1e-5);
}

TEST(NetTurns, PoolingStillTellsPlacesApartAndTrains) {
    NetConfig c = test::TinyNetConfig();
    c.elevation_forward = false;
    c.structural_turns = 2;
    torch::manual_seed(12);
    net::CoralVlad model(c);
    model->train();
    const torch::Tensor d = model->forward(net::RandomInput(c, 3, 9));
    EXPECT_GT((d[0] - d[1]).norm().item<float>(), 1e-4);
    d.sum().backward();
    double grad = 0;
    for (const auto& p : model->structural->parameters())
        if (p.grad().defined()) grad += p.grad().abs().sum().item<double>();
    EXPECT_GT(grad, 0.0);
}

TEST(NetTurns, ConfigChecksAndYaml) {
    NetConfig c = test::TinyNetConfig();
    c.structural_turns = 3;
    EXPECT_NE(Validate(c).message().find("structural_turns"), std::string::npos);
    c = test::TinyNetConfig(FusionVariant::kVisOnly);
    c.structural_turns = 2;
    EXPECT_NE(Validate(c).message().find("vis-only"), std::string::npos);
    c = test::TinyNetConfig();
    c.elevation_cols = 48;
    c.structural_turns = 4;
    EXPECT_NE(Validate(c).message().find("square"), std::string::npos);
    c.structural_turns = 2;  // a half turn maps any rectangle onto itself
    EXPECT_TRUE(Validate(c).ok());

    // Off: the config text of older models is unchanged (their fingerprints hash it).
    Result<NetConfig> lite = NetPreset("lite");
    ASSERT_TRUE(lite.ok());
    EXPECT_EQ(NetConfigToYamlText(*lite).find("structural_turns"), std::string::npos);
    Result<NetConfig> on = NetConfigFromYamlText("model: {preset: lite, structural_turns: 2}");
    ASSERT_TRUE(on.ok()) << on.status().ToString();
    EXPECT_EQ(on->structural_turns, 2);
    Result<NetConfig> back = NetConfigFromYamlText(NetConfigToYamlText(*on));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back->structural_turns, 2);
    EXPECT_FALSE(NetConfigFromYamlText("model: {preset: lite, structural_turns: 8}").ok());
}

}  // namespace
}  // namespace coral
