// The bad-input corpus of tests/bad_inputs/: every case of cases.txt runs through the CLI and must
// exit 2 with one last stderr line "fcgrasp: error: <file>: <what is wrong>", leaving no output.
// Also feeds the corpus and the fuzzers' regression inputs to the fuzzed entry points in-process.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "grasp/error.hpp"
#include "io/image_check.hpp"
#include "io/pcd_header.hpp"
#include "pipeline/config.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = fs::path(FCGRASP_SOURCE_DIR) / "tests" / "bad_inputs";

struct BadInput {
    std::string name, args, file, expected;
};

void PrintTo(const BadInput& c, std::ostream* os) { *os << c.name; }

std::string trim(const std::string& text) {
    const auto begin = text.find_first_not_of(' ');
    if (begin == std::string::npos) return "";
    return text.substr(begin, text.find_last_not_of(' ') - begin + 1);
}

/// cases.txt: `name | command | file named | expected text`; # starts a comment line.
std::vector<BadInput> read_cases() {
    std::vector<BadInput> cases;
    std::ifstream in(kCorpus / "cases.txt");
    for (std::string line; std::getline(in, line);) {
        if (line.empty() || line[0] == '#') continue;
        std::vector<std::string> parts;
        std::size_t start = 0;
        for (int k = 0; k < 3; ++k) {
            const std::size_t bar = line.find(" | ", start);
            if (bar == std::string::npos) break;
            parts.push_back(trim(line.substr(start, bar - start)));
            start = bar + 3;
        }
        parts.push_back(trim(line.substr(start)));
        if (parts.size() != 4) {
            cases.push_back({"malformed_line", line, "", ""});
            continue;
        }
        cases.push_back({parts[0], parts[1], parts[2], parts[3]});
    }
    return cases;
}

struct CliRun {
    int code = -1;
    bool signalled = false;
    std::string err;
    std::string last_line() const {
        std::istringstream s(err);
        std::string line, last;
        while (std::getline(s, line))
            if (!line.empty()) last = line;
        return last;
    }
};

CliRun run_cli(const std::string& args, const fs::path& err) {
    const std::string cmd =
        std::string(FCGRASP_BINARY) + " " + args + " 2>" + err.string() + " >/dev/null";
    const int status = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    CliRun r;
    r.err = text.str();
    // The shell reports a signal as 128 + n.
    r.signalled = WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) > 128);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
    for (std::size_t at = 0; (at = text.find(from, at)) != std::string::npos; at += to.size())
        text.replace(at, from.size(), to);
    return text;
}

class BadInputCorpus : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputCorpus, ExitsTwoNamingTheFileWithNoOutput) {
    const BadInput& c = GetParam();
    ASSERT_NE(c.name, "malformed_line") << "cases.txt: " << c.args;
    const fs::path dir = fs::path(::testing::TempDir()) /
                         ("fcgrasp_bad_" + c.name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const fs::path out = dir / "out";
    fs::create_directories(out);
    std::string args = replace_all(c.args, "{dir}", kCorpus.string());
    args = replace_all(args, "{out}", out.string());
    const CliRun r = run_cli(args, dir / "stderr.txt");
    EXPECT_FALSE(r.signalled) << r.err;
    EXPECT_EQ(r.code, 2) << r.err;
    // Sanitizer reports and crashes print more after the error line, or no error line at all.
    EXPECT_EQ(r.err.find("Sanitizer"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("runtime error"), std::string::npos) << r.err;
    const std::string last = r.last_line();
    EXPECT_EQ(last.rfind("fcgrasp: error: ", 0), 0u) << last;
    if (c.file != "-") {
        EXPECT_NE(last.find(c.file), std::string::npos) << last;
    }
    EXPECT_NE(last.find(c.expected), std::string::npos) << last;
    for (const auto& entry : fs::recursive_directory_iterator(out))
        EXPECT_TRUE(entry.is_directory()) << "left behind: " << entry.path();
    fs::remove_all(dir);
}

std::string case_name(const ::testing::TestParamInfo<BadInput>& info) {
    std::string name = info.param.name;
    for (char& ch : name)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
    return name + "_" + std::to_string(info.index);
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInputCorpus, ::testing::ValuesIn(read_cases()), case_name);

TEST(BadInputCorpusManifest, HasAtLeastThirtyCasesAndEveryFileExists) {
    const std::vector<BadInput> cases = read_cases();
    EXPECT_GE(cases.size(), 30u);
    for (const BadInput& c : cases) {
        std::istringstream words(c.args);
        for (std::string word; words >> word;) {
            if (word.rfind("{dir}/", 0) != 0) continue;
            EXPECT_TRUE(fs::exists(kCorpus / word.substr(6))) << c.name << ": " << word;
        }
    }
}

std::string read_bytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

/// Runs `f` on every file of the corpus whose name starts with `prefix` and ends with `ext`;
/// each may be rejected only with an InputError (anything else would exit 1 as "internal").
template <class F>
int feed(const std::string& prefix, const std::string& ext, F&& f) {
    int fed = 0;
    for (const auto& entry : fs::directory_iterator(kCorpus)) {
        const std::string name = entry.path().filename().string();
        if (name.rfind(prefix, 0) != 0 || entry.path().extension() != ext) continue;
        ++fed;
        const std::string bytes = read_bytes(entry.path());
        try {
            f(name, bytes);
        } catch (const InputError&) {
        } catch (const std::exception& e) {
            ADD_FAILURE() << name << ": not an InputError: " << e.what();
        }
    }
    return fed;
}

// The fuzz entry points on the corpus, so the regressions run in every `make test`.
TEST(BadInputEntryPoints, PcdChecksRejectTheCorpusWithInputErrors) {
    int fed = 0;
    for (const char* prefix : {"pcd_", "fuzz_pcd_"})
        fed += feed(prefix, ".pcd", [](const std::string& name, const std::string& bytes) {
            check_pcd_bytes(name, bytes);
        });
    EXPECT_GT(fed, 0);
    for (const char* name :
         {"pcd_truncated_binary.pcd", "pcd_ten_million_binary.pcd",
          "pcd_compressed_corrupt_size.pcd", "pcd_points_smaller_binary.pcd",
          "fuzz_pcd_columns_huge_alloc.pcd", "fuzz_pcd_whitespace_header_line.pcd"}) {
        EXPECT_THROW(check_pcd_bytes(name, read_bytes(kCorpus / name)), InputError) << name;
    }
}

TEST(BadInputEntryPoints, ImageChecksRejectTheCorpusWithInputErrors) {
    int fed = 0;
    for (const char* prefix : {"depth_", "fuzz_depth_"})
        fed += feed(prefix, ".png", [](const std::string& name, const std::string& bytes) {
            check_encoded_image(name, bytes, "a depth image");
        });
    EXPECT_GT(fed, 0);
    EXPECT_THROW(check_encoded_image("huge", read_bytes(kCorpus / "depth_huge_header.png"), "x"),
                 InputError);
    const EncodedImageInfo info =
        check_encoded_image("zero", read_bytes(kCorpus / "depth_zero.png"), "x");
    EXPECT_EQ(info.width, 4u);
    EXPECT_EQ(info.height, 3u);
}

TEST(BadInputEntryPoints, ConfigLoaderRejectsTheCorpusWithInputErrors) {
    int fed = 0;
    for (const char* prefix : {"yaml_", "fuzz_config_"})
        fed += feed(prefix, ".yaml", [](const std::string& name, const std::string& text) {
            parse_pipeline_config(text, kCorpus.string(), {}, name);
        });
    EXPECT_GT(fed, 0);
}

}  // namespace
}  // namespace fcgrasp
