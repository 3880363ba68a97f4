// Low-precision inference (issue 15): the model_precision key, the precision a model loads at,
// and bf16 descriptors close to the fp32 ones (skipped on CPUs without AVX512-BF16).
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <cmath>

#include "common/net/BenchInput.hpp"
#include "common/net/DescriptorModel.hpp"
#include "common/net/NetYaml.hpp"
#include "common/net/Precision.hpp"
#include "server/ConfigReport.hpp"
#include "server/ModelLoad.hpp"
#include "server/ServerConfig.hpp"
#include "tests/unit/NetTestUtil.hpp"
#include "tests/unit/TempYaml.hpp"

namespace coral {
namespace {

std::string Write(const std::string& text) {
    return testing::WriteTempYaml("coral_model_precision", text);
}

double Cosine(const Descriptor& a, const Descriptor& b) {
    double dot = 0, aa = 0, bb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        dot += double(a[i]) * b[i];
        aa += double(a[i]) * a[i];
        bb += double(b[i]) * b[i];
    }
    return dot / std::sqrt(aa * bb);
}

#define SKIP_WITHOUT_BF16()                                                                   \
    if (!net::CpuHasAvx512Bf16())                                                             \
    GTEST_SKIP() << "this CPU has no AVX512-BF16 (cpuinfo flag avx512_bf16): bf16 inference " \
                    "is refused here"

TEST(ModelPrecisionConfig, DefaultsToFp32AndReadsBf16AndInt8) {
    auto c = server::LoadServerConfig(Write("model: m.coral\n"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(c->model_precision, "fp32");
    c = server::LoadServerConfig(Write("model: m.coral\nmodel_precision: bf16\n"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(c->model_precision, "bf16");
    EXPECT_TRUE(server::ValidateServerConfig(*c).ok());
    c = server::LoadServerConfig(Write("model: m.coral\nmodel_precision: int8\n"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(c->model_precision, "int8");
    EXPECT_TRUE(server::ValidateServerConfig(*c).ok());
    c = server::LoadServerConfig(Write("model: m.coral\nmodel_precision: auto\n"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(c->model_precision, "auto");
    EXPECT_TRUE(server::ValidateServerConfig(*c).ok());
}

TEST(ModelPrecisionConfig, RefusesAnotherPrecisionNamingTheKey) {
    auto c = server::LoadServerConfig(Write("model: m.coral\nmodel_precision: fp16\n"));
    const Status s = c.ok() ? server::ValidateServerConfig(*c) : c.status();
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("model_precision"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("fp16"), std::string::npos) << s.message();
}

TEST(ModelPrecisionConfig, ReportReadsBack) {
    server::ServerConfig c;
    c.model_path = "m.coral";
    c.model_precision = "bf16";
    const std::string yaml = server::ServerConfigToYaml(c);
    EXPECT_NE(yaml.find("model_precision: bf16"), std::string::npos) << yaml;
    auto back = server::LoadServerConfig(Write(yaml));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->model_precision, "bf16");
}

TEST(ModelPrecision, RefusesAnUnknownPrecision) {
    ModelLoadOptions options;
    options.precision = "int4";
    auto m = DescriptorModel::CreateUntrained("lite", 1, options);
    ASSERT_FALSE(m.ok());
    EXPECT_EQ(m.status().code(), StatusCode::kBadInput);
    EXPECT_NE(m.status().message().find("fp32, bf16 or int8"), std::string::npos)
        << m.status().message();
}

TEST(ModelPrecision, Fp32IsTheDefaultWithFullAgreement) {
    auto m = DescriptorModel::CreateUntrained("lite", 1);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    EXPECT_EQ((*m)->info().precision, "fp32");
    EXPECT_EQ((*m)->info().precision_cosine, 1.0);
}

TEST(ModelPrecision, Bf16RefusedWithoutAvx512Bf16) {
    if (net::CpuHasAvx512Bf16()) GTEST_SKIP() << "this CPU has AVX512-BF16";
    ModelLoadOptions options;
    options.precision = "bf16";
    auto m = DescriptorModel::CreateUntrained("lite", 1, options);
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.status().message().find("AVX512-BF16"), std::string::npos);
}

// The shipped preset's shapes: an untrained lite model embeds the same observations at fp32 and
// bf16 to within cosine 0.99, and its load-time check agrees.
TEST(ModelPrecision, Bf16LiteDescriptorsCloseToFp32) {
    SKIP_WITHOUT_BF16();
    ModelLoadOptions bf16;
    bf16.precision = "bf16";
    auto full = DescriptorModel::CreateUntrained("lite", 5);
    auto low = DescriptorModel::CreateUntrained("lite", 5, bf16);
    ASSERT_TRUE(full.ok() && low.ok()) << low.status().ToString();
    EXPECT_EQ((*low)->info().precision, "bf16");
    EXPECT_GE((*low)->info().precision_cosine, 0.99);
    EXPECT_LT((*low)->info().precision_cosine, 1.0);  // bf16 did run
    EXPECT_EQ((*low)->info().fingerprint, (*full)->info().fingerprint);
    auto config = NetPreset("lite");
    ASSERT_TRUE(config.ok());
    std::vector<PlaceObservation> observations;
    for (uint64_t seed : {1, 2, 3}) observations.push_back(test::TinyObservation(*config, seed));
    std::vector<const PlaceObservation*> batch;
    for (const auto& o : observations) batch.push_back(&o);
    auto a = (*full)->Embed(batch);
    auto b = (*low)->Embed(batch);
    ASSERT_TRUE(a.ok() && b.ok()) << b.status().ToString();
    for (size_t i = 0; i < batch.size(); ++i) {
        const double cosine = Cosine((*a)[i], (*b)[i]);
        EXPECT_GE(cosine, 0.99) << "observation " << i;
        EXPECT_LT(cosine, 1.0 - 1e-9) << "observation " << i;  // not the fp32 path again
    }
}

// Every fusion variant and rotation pooling run in bf16; the fp32 fold stays usable beside the
// bf16 one (the load-time check uses it), and training drops both.
TEST(ModelPrecision, EveryVariantRunsInBf16) {
    SKIP_WITHOUT_BF16();
    for (FusionVariant v : {FusionVariant::kConFour, FusionVariant::kSumFirst,
                            FusionVariant::kEleOnly, FusionVariant::kVisOnly}) {
        torch::manual_seed(3);
        NetConfig config = test::TinyNetConfig(v);
        config.structural_turns = v == FusionVariant::kVisOnly ? 1 : 2;
        net::CoralVlad model(config);
        model->eval();
        net::FoldBatchNorms(*model);
        const net::NetInput in = net::RandomInput(config, 2, 5);
        c10::InferenceMode guard;
        const torch::Tensor fp32 = model->forward(in);
        ASSERT_TRUE(net::SetPrecision(*model, "bf16", /*channels_last=*/true).ok());
        const torch::Tensor bf16 = model->forward(in);
        EXPECT_EQ(bf16.scalar_type(), torch::kFloat) << ToString(v);
        EXPECT_GE(net::MinRowCosine(fp32, bf16), 0.99) << ToString(v);
        EXPECT_GE(net::PrecisionAgreement(*model), 0.99) << ToString(v);
        EXPECT_EQ(model->streams.dtype, torch::kBFloat16);  // the check restores the format
        ASSERT_TRUE(net::SetPrecision(*model, "fp32", /*channels_last=*/false).ok());
        EXPECT_LT((model->forward(in) - fp32).abs().max().item<float>(), 1e-5) << ToString(v);
    }
}

TEST(ModelPrecision, SetPrecisionNeedsTheFold) {
    SKIP_WITHOUT_BF16();
    net::CoralVlad model(test::TinyNetConfig());
    model->eval();
    EXPECT_FALSE(net::SetPrecision(*model, "bf16", true).ok());
    net::FoldBatchNorms(*model);
    ASSERT_TRUE(net::SetPrecision(*model, "bf16", true).ok());
    model->train();
    for (const auto& m : model->modules())
        if (auto* cb = dynamic_cast<net::ConvBnImpl*>(m.get())) {
            EXPECT_FALSE(cb->low_weight.defined());
        }
}

// A tiny untrained model file and a server config that loads it at `precision`.
server::ServerConfig ServerConfigForTinyModel(const std::string& precision) {
    auto made = DescriptorModel::CreateUntrained(NetConfigToYamlText(test::TinyNetConfig()), 9);
    EXPECT_TRUE(made.ok());
    server::ServerConfig c;
    c.model_path = Write("") + ".coral";
    EXPECT_TRUE(made.ok() && (*made)->Save(c.model_path).ok());
    c.model_precision = precision;
    return c;
}

// coral-server's load: model_precision reaches the model, which then serves at it.
TEST(ModelPrecision, ServerLoadsAtTheConfiguredPrecision) {
    SKIP_WITHOUT_BF16();
    auto loaded = server::LoadServerModel(ServerConfigForTinyModel("bf16"));
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_EQ((*loaded)->info().precision, "bf16");
    EXPECT_GE((*loaded)->info().precision_cosine, server::kMinPrecisionCosine);
}

// int8 reaches the model too, where this CPU runs it, and passes the same check; elsewhere it
// is refused naming the instructions it needs.
TEST(ModelPrecision, ServerLoadsAtInt8WhereTheCpuRunsIt) {
    auto loaded = server::LoadServerModel(ServerConfigForTinyModel("int8"));
    if (!net::CpuHasAvx512Bf16() || !net::CpuHasAvx512Vnni()) {
        ASSERT_FALSE(loaded.ok());
        EXPECT_NE(loaded.status().message().find("AVX512"), std::string::npos)
            << loaded.status().ToString();
        return;
    }
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_EQ((*loaded)->info().precision, "int8");
    EXPECT_GE((*loaded)->info().precision_cosine, server::kMinPrecisionCosine);
    EXPECT_LT((*loaded)->info().precision_cosine, 1.0);  // int8 did run
}

// auto: bf16 where this CPU runs it (and the check passes), fp32 elsewhere; a missing model
// is still refused.
TEST(ModelPrecision, ServerAutoPicksBf16OnlyWhereTheCpuRunsIt) {
    server::ServerConfig c = ServerConfigForTinyModel("auto");
    auto loaded = server::LoadServerModel(c);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_EQ((*loaded)->info().precision, net::CpuHasAvx512Bf16() ? "bf16" : "fp32");
    c.model_path += ".missing";
    // Refused once, as the file it is, without a log line that promises an fp32 model.
    auto log = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(32);
    spdlog::default_logger()->sinks().push_back(log);
    auto missing = server::LoadServerModel(c);
    spdlog::default_logger()->sinks().pop_back();
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.status().message().find(c.model_path), std::string::npos)
        << missing.status().ToString();
    for (const std::string& line : log->last_formatted())
        EXPECT_EQ(line.find("serving at fp32"), std::string::npos) << line;
}

}  // namespace
}  // namespace coral
