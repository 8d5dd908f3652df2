// The one atomic file writer: exact bytes, replacement, no temporary left, errors naming the path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "grasp/error.hpp"
#include "io/atomic_file.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

class AtomicFile : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_atomic_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::string read(const std::string& name) const {
        std::ifstream in(path(name), std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), {});
    }
    std::vector<std::string> names() const {
        std::vector<std::string> out;
        for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename());
        return out;
    }
    fs::path dir_;
};

TEST_F(AtomicFile, WritesTheExactBytesAndReplacesAnOldFile) {
    const std::string bytes("a\0b\r\n\xff", 6);
    write_file_atomically(path("f.bin"), bytes);
    EXPECT_EQ(read("f.bin"), bytes);
    write_file_atomically(path("f.bin"), "second");
    EXPECT_EQ(read("f.bin"), "second");
    write_file_atomically(path("f.bin"), "");
    EXPECT_EQ(read("f.bin"), "");
    EXPECT_EQ(names(), std::vector<std::string>{"f.bin"});  // no temporary left
}

TEST_F(AtomicFile, AMissingFolderIsAnErrorNamingThePath) {
    const std::string bad = path("missing/f.bin");
    try {
        write_file_atomically(bad, "x");
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), bad);
        EXPECT_EQ(e.message(), "cannot write the output file (does its folder exist?)");
    }
    EXPECT_TRUE(names().empty());
}

TEST_F(AtomicFile, AFolderInTheWayKeepsItAndLeavesNoTemporary) {
    fs::create_directories(dir_ / "taken" / "inside");
    try {
        write_file_atomically(path("taken"), "x");
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), path("taken"));
        EXPECT_EQ(e.message().rfind("cannot move the output into place: ", 0), 0u) << e.message();
    }
    EXPECT_TRUE(fs::is_directory(dir_ / "taken" / "inside"));
    EXPECT_EQ(names(), std::vector<std::string>{"taken"});
}

}  // namespace
}  // namespace fcgrasp
