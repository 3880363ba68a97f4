// InputFile / ReadWholeFile: the size cap is checked before anything is allocated (a sparse
// terabyte file costs nothing), reads past the end are statuses, and every error names the path.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/core/InputFile.hpp"

namespace fs = std::filesystem;
using namespace coral;

namespace {

constexpr uint64_t kTerabyte = 1ull << 40;

class InputFileTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("coral_inputfile_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
        path_ = (dir_ / "data.bin").string();
    }
    void TearDown() override { fs::remove_all(dir_); }

    void Write(const std::string& bytes) const {
        std::ofstream(path_, std::ios::binary | std::ios::trunc) << bytes;
    }

    fs::path dir_;
    std::string path_;
};

TEST_F(InputFileTest, ReadsWholeFileWithinTheCap) {
    Write("0123456789");
    auto bytes = ReadWholeFile(path_, 10);
    ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
    EXPECT_EQ(std::string(bytes->begin(), bytes->end()), "0123456789");
    auto text = ReadFileToString(path_, 10);
    ASSERT_TRUE(text.ok());
    EXPECT_EQ(*text, "0123456789");
}

TEST_F(InputFileTest, FileOverTheCapIsRefusedNamingPathSizeAndCap) {
    Write(std::string(100, 'x'));
    for (const Status& s :
         {ReadWholeFile(path_, 99).status(), ReadFileToString(path_, 99).status()}) {
        EXPECT_EQ(s.code(), StatusCode::kBadInput);
        EXPECT_NE(s.message().find(path_), std::string::npos) << s.message();
        EXPECT_NE(s.message().find("100 bytes"), std::string::npos) << s.message();
        EXPECT_NE(s.message().find("exceeds the limit of 99 bytes"), std::string::npos)
            << s.message();
    }
}

TEST_F(InputFileTest, SparseTerabyteFileIsRefusedWithoutAllocatingIt) {
    const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    const bool sparse = ::ftruncate(fd, static_cast<off_t>(kTerabyte)) == 0;
    ::close(fd);
    if (!sparse) GTEST_SKIP() << "this filesystem refuses a 1 TB sparse file";
    auto bytes = ReadWholeFile(path_, 1u << 30);
    ASSERT_FALSE(bytes.ok());
    EXPECT_NE(bytes.status().message().find(std::to_string(kTerabyte)), std::string::npos)
        << bytes.status().message();

    // The header can still be read and checked first.
    auto file = InputFile::Open(path_);
    ASSERT_TRUE(file.ok());
    EXPECT_EQ(file->size(), kTerabyte);
    EXPECT_FALSE(file->CheckSize(1u << 30).ok());
    char head[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    ASSERT_TRUE(file->ReadExact(0, head, sizeof(head)).ok());
    EXPECT_EQ(head[0], 0);
}

TEST_F(InputFileTest, ReadsPastTheEndAreStatusesNotAllocations) {
    Write("0123456789");
    auto file = InputFile::Open(path_);
    ASSERT_TRUE(file.ok());
    char buf[8];
    const Status s = file->ReadExact(6, buf, 8);
    EXPECT_EQ(s.code(), StatusCode::kBadInput);
    EXPECT_NE(s.message().find("truncated"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(path_), std::string::npos);
    // A range beyond the file is refused before a buffer of that size is allocated.
    auto huge = file->ReadExact(0, size_t(1) << 60);
    ASSERT_FALSE(huge.ok());
    EXPECT_NE(huge.status().message().find("truncated"), std::string::npos);
    auto tail = file->ReadExact(8, 2);
    ASSERT_TRUE(tail.ok());
    EXPECT_EQ(std::string(tail->begin(), tail->end()), "89");
}

TEST_F(InputFileTest, MissingFileIsNotFoundAndFolderIsBadInput) {
    auto missing = InputFile::Open(path_ + ".nope");
    EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
    EXPECT_NE(missing.status().message().find(path_ + ".nope"), std::string::npos);
    auto folder = ReadWholeFile(dir_.string(), 1 << 20);
    EXPECT_EQ(folder.status().code(), StatusCode::kBadInput);
    EXPECT_NE(folder.status().message().find("not a regular file"), std::string::npos);
}

}  // namespace
