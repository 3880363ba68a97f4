// TensorMemory: libtorch's CPU tensors reuse the memory of freed large tensors (so a forward
// pass does not page-fault through fresh mappings), smaller ones stay with malloc, and the idle
// blocks stay under their cap.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdint>
#include <thread>
#include <vector>

#include "common/net/TensorMemory.hpp"

namespace coral::net {
namespace {

torch::Tensor Bytes(size_t n) { return torch::empty({static_cast<int64_t>(n)}, torch::kUInt8); }

class TensorMemoryTest : public ::testing::Test {
  protected:
    void SetUp() override { UseTensorMemoryCache(); }
};

TEST_F(TensorMemoryTest, AFreedLargeTensorsMemoryServesTheNextOneOfItsSize) {
    torch::Tensor a = Bytes(48u << 20);  // above glibc's largest mmap threshold (32 MiB)
    void* first = a.data_ptr();
    a = torch::Tensor();
    const TensorMemoryStats before = GetTensorMemoryStats();
    EXPECT_GE(before.idle_bytes, size_t{48} << 20);
    torch::Tensor b = Bytes(48u << 20);
    EXPECT_EQ(b.data_ptr(), first);
    const TensorMemoryStats after = GetTensorMemoryStats();
    EXPECT_EQ(after.hits, before.hits + 1);
    EXPECT_LT(after.idle_bytes, before.idle_bytes);
    // Written and read back like any tensor.
    b.fill_(7);
    EXPECT_EQ(b.sum().item<int64_t>(), int64_t{7} * (48 << 20));
}

TEST_F(TensorMemoryTest, DataIsAlignedAsLibtorchAlignsIt) {
    for (size_t n :
         {size_t{1}, size_t{1000}, size_t{3} << 20, size_t{40} << 20, size_t{41} << 20}) {
        torch::Tensor t = Bytes(n);
        EXPECT_EQ(reinterpret_cast<uintptr_t>(t.data_ptr()) % 64, 0u) << n;
    }
}

TEST_F(TensorMemoryTest, SmallTensorsAreNotKept) {
    const TensorMemoryStats before = GetTensorMemoryStats();
    for (int i = 0; i < 20; ++i) Bytes(kMinCachedBytes / 2);  // malloc's heap serves these
    const TensorMemoryStats after = GetTensorMemoryStats();
    EXPECT_EQ(after.hits, before.hits);
    EXPECT_EQ(after.misses, before.misses);
    EXPECT_EQ(after.idle_bytes, before.idle_bytes);
}

TEST_F(TensorMemoryTest, AMuchSmallerRequestTakesANewBlockInsteadOfWastingAnIdleOne) {
    torch::Tensor big = Bytes(200u << 20);
    void* big_data = big.data_ptr();
    big = torch::Tensor();
    const TensorMemoryStats before = GetTensorMemoryStats();
    torch::Tensor half = Bytes(100u << 20);
    EXPECT_NE(half.data_ptr(), big_data);
    EXPECT_EQ(GetTensorMemoryStats().misses, before.misses + 1);
    // A little smaller (within a quarter) does take it.
    torch::Tensor near = Bytes(180u << 20);
    EXPECT_EQ(near.data_ptr(), big_data);
}

TEST_F(TensorMemoryTest, IdleBlocksStayUnderTheCapAndTheLatestFreedAreKept) {
    // Reserved, never touched: the pages are not made resident.
    std::vector<torch::Tensor> many;
    for (int i = 0; i < 5; ++i) many.push_back(Bytes(300u << 20));
    void* last = many.back().data_ptr();
    many.clear();  // frees in order: the last one freed is the newest idle block
    const TensorMemoryStats s = GetTensorMemoryStats();
    EXPECT_LE(s.idle_bytes, kMaxIdleBytes);
    EXPECT_GE(s.idle_bytes, size_t{600} << 20);
    torch::Tensor again = Bytes(300u << 20);
    EXPECT_EQ(again.data_ptr(), last);
    // A block larger than the cap itself is never kept.
    const size_t idle_before = GetTensorMemoryStats().idle_bytes;
    Bytes(kMaxIdleBytes + 1);
    EXPECT_EQ(GetTensorMemoryStats().idle_bytes, idle_before);
}

TEST_F(TensorMemoryTest, ThreadsTakeAndGiveBackBlocksConcurrently) {
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([t] {
            for (int i = 0; i < 200; ++i) {
                torch::Tensor x = Bytes(static_cast<size_t>((i % 5) + 33 + t) << 20);
                x.data_ptr<uint8_t>()[0] = static_cast<uint8_t>(i);
                x.data_ptr<uint8_t>()[x.numel() - 1] = static_cast<uint8_t>(t);
                ASSERT_EQ(x.data_ptr<uint8_t>()[0], static_cast<uint8_t>(i));
            }
        });
    for (auto& th : threads) th.join();
    const TensorMemoryStats s = GetTensorMemoryStats();
    EXPECT_LE(s.idle_bytes, kMaxIdleBytes);
    EXPECT_GT(s.hits, 0u);
}

}  // namespace
}  // namespace coral::net
