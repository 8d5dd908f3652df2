#include "pipeline/provenance.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "grasp/error.hpp"
#include "pipeline/sources/pose.hpp"
#include "pipeline/yaml_access.hpp"

#ifndef FCGRASP_VERSION
#define FCGRASP_VERSION "unknown"
#endif

namespace fcgrasp {

const char* program_version() { return FCGRASP_VERSION; }

namespace {

using DigestContext = std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)>;

DigestContext start_sha256() {
    DigestContext ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
    if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
        throw InputError("provenance", "OpenSSL cannot start a SHA-256");
    return ctx;
}

std::string finish_hex(EVP_MD_CTX* ctx) {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int length = 0;
    EVP_DigestFinal_ex(ctx, digest, &length);
    std::string hex;
    char two[3];
    for (unsigned int i = 0; i < length; ++i) {
        std::snprintf(two, sizeof(two), "%02x", digest[i]);
        hex += two;
    }
    return hex;
}

}  // namespace

std::string sha256_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, "cannot open the file to hash it");
    DigestContext ctx = start_sha256();
    std::vector<char> buffer(1 << 16);
    while (in) {
        in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
        const std::streamsize n = in.gcount();
        if (n > 0) EVP_DigestUpdate(ctx.get(), buffer.data(), static_cast<std::size_t>(n));
    }
    if (in.bad()) throw InputError(path, "reading the file failed while hashing it");
    return finish_hex(ctx.get());
}

std::string sha256_text(const std::string& text) {
    DigestContext ctx = start_sha256();
    EVP_DigestUpdate(ctx.get(), text.data(), text.size());
    return finish_hex(ctx.get());
}

std::vector<std::string> source_input_files(const YAML::Node& source) {
    std::vector<std::string> files;
    const auto add = [&files](const YAML::Node& n) {
        if (!n || !n.IsScalar()) return;
        const std::string f = n.as<std::string>();
        if (std::find(files.begin(), files.end(), f) == files.end()) files.push_back(f);
    };
    if (!source || !source.IsMap()) return files;
    for (const char* key : {"path", "depth", "mask", "intrinsics", "trajectory", "conf"})
        add(source[key]);
    for (const char* list : {"scans", "frames"})
        if (source[list] && source[list].IsSequence())
            for (const YAML::Node& item : source[list])
                if (item.IsMap())
                    for (const char* key : {"path", "depth", "mask"}) add(item[key]);
    if (source["conf"] && source["conf"].IsScalar())
        for (const NamedPose& scan : read_bunny_conf(source["conf"].as<std::string>()))
            add(YAML::Node(scan.path));
    return files;
}

nlohmann::json provenance(const PipelineConfig& config) {
    using nlohmann::json;
    json p = {{"program", "fcgrasp"}, {"version", program_version()}};
    if (!config.path.empty())
        p["config"] = {{"path", config.path}, {"sha256", sha256_file(config.path)}};
    json inputs = json::array();
    for (const std::string& f : source_input_files(config.source)) {
        std::error_code ec;
        const auto bytes = std::filesystem::file_size(f, ec);
        inputs.push_back({{"path", f}, {"sha256", sha256_file(f)}, {"bytes", ec ? 0 : bytes}});
    }
    p["inputs"] = inputs;
    p["resolved_config"] = yaml_to_json(config.resolved);
    return p;
}

}  // namespace fcgrasp
