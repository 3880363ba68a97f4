// coral-client's options refuse bad values before anything is sent, naming the option.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

struct Output {
    int rc = 0;
    std::string text;
};

Output RunClientTool(const std::string& args) {
    const char* dir = std::getenv("CORAL_BIN_DIR");
    const std::string command = std::string(dir ? dir : ".") + "/coral-client " + args + " 2>&1";
    Output out;
    FILE* p = popen(command.c_str(), "r");
    if (!p) return {-1, "popen failed"};
    std::array<char, 512> buf;
    while (fgets(buf.data(), buf.size(), p)) out.text += buf.data();
    out.rc = pclose(p);
    return out;
}

TEST(ClientToolOptions, BenchRobotPrefixMustMakeValidRobotIds) {
    for (const std::string& bad :
         {std::string("'a b'"), std::string("'x!'"), std::string(120, 'p')}) {
        SCOPED_TRACE(bad);
        Output out = RunClientTool("bench --dataset /tmp --run 01 --robot-prefix " + bad);
        EXPECT_NE(out.rc, 0);
        EXPECT_NE(out.text.find("--robot-prefix"), std::string::npos) << out.text;
    }
}

TEST(ClientToolOptions, BenchPlotMustBeAWritablePng) {
    for (const std::string& bad :
         {std::string("/tmp/cdf.jpg"), std::string("/no/such/dir/c.png")}) {
        SCOPED_TRACE(bad);
        Output out = RunClientTool("bench --dataset /tmp --run 01 --plot " + bad);
        EXPECT_NE(out.rc, 0);
        EXPECT_NE(out.text.find("--plot"), std::string::npos) << out.text;
    }
}

TEST(ClientToolOptions, BenchCsvMustBeInAFolderThatExistsAndWarmupNotNegative) {
    Output out = RunClientTool("bench --dataset /tmp --run 01 --csv /no/such/dir/q.csv");
    EXPECT_NE(out.rc, 0);
    EXPECT_NE(out.text.find("--csv"), std::string::npos) << out.text;
    for (const char* bad : {"-1", "x"}) {
        out = RunClientTool(std::string("bench --dataset /tmp --run 01 --warmup ") + bad);
        EXPECT_NE(out.rc, 0) << bad;
        EXPECT_NE(out.text.find("--warmup"), std::string::npos) << out.text;
    }
}

TEST(ClientToolOptions, BenchPhaseIsTogetherOrSpread) {
    for (const char* bad : {"apart", "", "Spread"}) {
        Output out =
            RunClientTool(std::string("bench --dataset /tmp --run 01 --phase '") + bad + "'");
        EXPECT_NE(out.rc, 0) << bad;
        EXPECT_NE(out.text.find("--phase"), std::string::npos) << out.text;
    }
}

TEST(ClientToolOptions, QueriesPerFrameMustBeFrom1To64) {
    for (const char* bad : {"0", "65", "-2", "x"}) {
        SCOPED_TRACE(bad);
        for (const char* command : {"bench", "replay --robot r1"}) {
            Output out = RunClientTool(std::string(command) +
                                       " --dataset /tmp --run 01 --queries-per-frame " + bad);
            EXPECT_NE(out.rc, 0);
            EXPECT_NE(out.text.find("--queries-per-frame"), std::string::npos) << out.text;
        }
    }
}

}  // namespace
