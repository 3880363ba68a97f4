// AtomicFileWriter: a committed write leaves no temp file, and stale temp files of processes that
// are gone are removed on the next write to the same path (live processes' files stay).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/core/AtomicFile.hpp"

namespace fs = std::filesystem;
using namespace coral;

namespace {

class AtomicFileTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("coral_atomicfile_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
        path_ = (dir_ / "target.bin").string();
    }
    void TearDown() override { fs::remove_all(dir_); }

    void Touch(const std::string& path) const { std::ofstream(path) << "stale"; }
    std::string Read(const std::string& path) const {
        std::ifstream in(path, std::ios::binary);
        return {std::istreambuf_iterator<char>(in), {}};
    }

    fs::path dir_;
    std::string path_;
};

// A pid that no process has (kill fails with ESRCH), or -1 if none was found.
pid_t DeadPid() {
    for (pid_t pid = 999999; pid > 900000; --pid)
        if (::kill(pid, 0) != 0 && errno == ESRCH) return pid;
    return -1;
}

TEST_F(AtomicFileTest, CommitReplacesTheFileAndLeavesNoTempFile) {
    ASSERT_TRUE(WriteFileAtomically(path_, "old", 3).ok());
    ASSERT_TRUE(WriteFileAtomically(path_, "new bytes", 9).ok());
    EXPECT_EQ(Read(path_), "new bytes");
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(dir_)) {
        ++files;
        EXPECT_EQ(e.path().filename(), "target.bin");
    }
    EXPECT_EQ(files, 1u);
}

TEST_F(AtomicFileTest, OpenRemovesStaleTempFilesOfDeadProcessesOnly) {
    const pid_t dead = DeadPid();
    if (dead < 0) GTEST_SKIP() << "every pid from 900001 to 999999 is in use";
    const std::string stale = path_ + ".tmp." + std::to_string(dead);
    const std::string live = path_ + ".tmp." + std::to_string(::getppid());
    const std::string other_target = (dir_ / "other.bin").string() + ".tmp." + std::to_string(dead);
    const std::string not_a_pid = path_ + ".tmp.12ab";
    for (const auto& p : {stale, live, other_target, not_a_pid}) Touch(p);

    ASSERT_TRUE(WriteFileAtomically(path_, "data", 4).ok());
    EXPECT_FALSE(fs::exists(stale)) << "a dead writer's temp file is removed";
    EXPECT_TRUE(fs::exists(live)) << "a live process may still be writing it";
    EXPECT_TRUE(fs::exists(other_target)) << "another target's temp file is not ours to remove";
    EXPECT_TRUE(fs::exists(not_a_pid));
    EXPECT_EQ(Read(path_), "data");

    // A writer that is abandoned (no Commit) also cleans up first, and removes its own file.
    Touch(stale);
    {
        AtomicFileWriter w;
        ASSERT_TRUE(w.Open(path_).ok());
        EXPECT_FALSE(fs::exists(stale));
        EXPECT_TRUE(fs::exists(w.temp_path()));
    }
    EXPECT_FALSE(fs::exists(path_ + ".tmp." + std::to_string(::getpid())));
    EXPECT_EQ(Read(path_), "data");
}

}  // namespace
