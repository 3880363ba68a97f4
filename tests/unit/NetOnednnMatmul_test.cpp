// OnednnMatmul (NetVLAD's products on oneDNN): libtorch's product for plain and transposed
// operands, with and without a bias; what it cannot take goes back to the caller.
#include <gtest/gtest.h>

#include "common/net/onednn/OnednnMatmul.hpp"
#include "tests/unit/NetTestUtil.hpp"

namespace coral {
namespace {

TEST(OnednnMatmul, EqualsLibtorchForTransposedOperandsAndABias) {
    torch::manual_seed(9);
    const torch::Tensor a = torch::randn({37, 50}), b = torch::randn({50, 21});
    const torch::Tensor bias = torch::randn({21});
    c10::InferenceMode guard;
    struct Case {
        torch::Tensor a, b;
    };
    // Plain, a transposed, b transposed, both.
    for (const Case& c :
         {Case{a, b}, Case{a.t().contiguous().t(), b}, Case{a, b.t().contiguous().t()},
          Case{a.t().contiguous().t(), b.t().contiguous().t()}}) {
        const torch::Tensor got = net::OnednnMatmul(c.a, c.b);
        if (!got.defined()) GTEST_SKIP() << "oneDNN has only its reference matmul on this CPU";
        ASSERT_EQ(got.sizes(), (std::vector<int64_t>{37, 21}));
        EXPECT_TRUE(got.is_contiguous());
        EXPECT_LT(test::MaxAbsDiff(got, torch::mm(a, b)), 1e-4);
        const torch::Tensor with_bias = net::OnednnMatmul(c.a, c.b, bias);
        ASSERT_TRUE(with_bias.defined());
        EXPECT_LT(test::MaxAbsDiff(with_bias, torch::addmm(bias, a, b)), 1e-4);
    }
}

TEST(OnednnMatmul, LeavesWhatItCannotTakeToTheCaller) {
    const torch::Tensor a = torch::randn({4, 5}), b = torch::randn({5, 3});
    EXPECT_FALSE(net::OnednnMatmul(a, torch::randn({4, 3})).defined());  // sizes
    EXPECT_FALSE(net::OnednnMatmul(a.to(torch::kDouble), b).defined());
    EXPECT_FALSE(net::OnednnMatmul(a.view({4, 5, 1}), b).defined());
    EXPECT_FALSE(net::OnednnMatmul(a, b, torch::randn({4})).defined());  // bias size
    const torch::Tensor weight = torch::randn({5, 3}, torch::requires_grad());
    EXPECT_FALSE(net::OnednnMatmul(a, weight).defined()) << "it would record a gradient";
    {
        torch::NoGradGuard no_grad;  // a parameter in inference
        EXPECT_TRUE(net::OnednnMatmul(a, weight).defined());
    }
    EXPECT_FALSE(net::OnednnMatmul(torch::randn({0, 5}), b).defined());
}

}  // namespace
}  // namespace coral
