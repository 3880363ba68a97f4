#include "server/MapAuthorizer.hpp"

#include <openssl/evp.h>
#include <openssl/x509.h>

#include <algorithm>
#include <memory>

namespace coral::server {

namespace {

// "CN=a,O=b" -> {{"O","b"},{"CN","a"}}: RFC 2253 lists the RDNs last first.
Result<std::vector<std::pair<std::string, std::string>>> ParseSubject(const std::string& s) {
    if (s.empty()) return Status::BadInput("an admin subject is empty");
    if (s.find_first_of("\\+\"#;<>") != std::string::npos)
        return Status::BadInput("admin subject '" + s +
                                "': escaped or multi-valued names are not supported");
    std::vector<std::pair<std::string, std::string>> rdns;
    size_t begin = 0;
    while (begin <= s.size()) {
        const size_t end = std::min(s.find(',', begin), s.size());
        const std::string part = s.substr(begin, end - begin);
        const size_t eq = part.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == part.size())
            return Status::BadInput("admin subject '" + s + "': '" + part +
                                    "' is not KEY=VALUE (RFC 2253, e.g. CN=coral-admin,O=CORAL)");
        rdns.emplace_back(part.substr(0, eq), part.substr(eq + 1));
        begin = end + 1;
    }
    std::reverse(rdns.begin(), rdns.end());
    return rdns;
}

}  // namespace

MapAuthorizer AllowOperations(const std::vector<std::string>& operations) {
    return [operations](const MapJob& job) {
        const std::string op = ToString(job.op);
        if (std::find(operations.begin(), operations.end(), op) != operations.end())
            return Status::Ok();
        return Status::Denied("map operation '" + op +
                              "' is not allowed by this server (map_operations)");
    };
}

Result<std::array<uint8_t, 6>> AuthenticatedPrefixOf(const std::string& subject) {
    auto rdns = ParseSubject(subject);
    if (!rdns.ok()) return rdns.status();
    std::unique_ptr<X509_NAME, decltype(&X509_NAME_free)> name(X509_NAME_new(), X509_NAME_free);
    for (const auto& [key, value] : *rdns) {
        // The string types follow OpenSSL's default mask (UTF8String), as `openssl req` uses.
        if (X509_NAME_add_entry_by_txt(name.get(), key.c_str(), MBSTRING_UTF8,
                                       reinterpret_cast<const unsigned char*>(value.c_str()), -1,
                                       -1, 0) != 1)
            return Status::BadInput("admin subject '" + subject + "': unknown attribute '" + key +
                                    "'");
    }
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int length = 0;
    if (X509_NAME_digest(name.get(), EVP_sha256(), md, &length) != 1 || length < 6)
        return Status::Internal("SHA-256 of the subject name failed");
    // As PKI-DH's adjust_participant_key: a set top bit, then md bits 0..46.
    std::array<uint8_t, 6> prefix{};
    prefix[0] = static_cast<uint8_t>(0x80 | (md[0] >> 1));
    for (int i = 1; i < 6; ++i) prefix[i] = static_cast<uint8_t>((md[i - 1] << 7) | (md[i] >> 1));
    return prefix;
}

Result<MapAuthorizer> AdminsOnly(const std::vector<std::string>& admin_subjects,
                                 MapAuthorizer next) {
    std::vector<std::array<uint8_t, 6>> admins;
    std::string names;
    for (const auto& subject : admin_subjects) {
        auto prefix = AuthenticatedPrefixOf(subject);
        if (!prefix.ok()) return prefix.status();
        admins.push_back(*prefix);
        names += (names.empty() ? "" : "; ") + subject;
    }
    if (names.empty()) names = "none configured";
    return MapAuthorizer([admins, names, next](const MapJob& job) {
        if (job.op != MapOp::kInfo) {
            const bool admin = std::any_of(admins.begin(), admins.end(), [&](const auto& a) {
                return std::equal(a.begin(), a.end(), job.peer_prefix.begin());
            });
            if (!admin)
                return Status::Denied("map operation '" + std::string(ToString(job.op)) +
                                      "' needs an admin identity (security.admin_subjects: " +
                                      names + "); participant " + job.peer + " is not one");
        }
        return next(job);
    });
}

}  // namespace coral::server
