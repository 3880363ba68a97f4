#include "idl/dds/Security.hpp"

#include <filesystem>

namespace coral::dds {

namespace fs = std::filesystem;

Result<SecurityConfig> ResolveSecurityFiles(const SecurityConfig& config,
                                            const std::string& where) {
    if (!config.enabled) return config;
    SecurityConfig r = config;
    struct File {
        std::string* path;
        const char* key;
        const char* enclave_name;
    };
    const File files[] = {{&r.identity_ca, "identity_ca", "identity_ca.cert.pem"},
                          {&r.certificate, "certificate", "cert.pem"},
                          {&r.private_key, "private_key", "key.pem"},
                          {&r.permissions_ca, "permissions_ca", "permissions_ca.cert.pem"},
                          {&r.governance, "governance", "governance.p7s"},
                          {&r.permissions, "permissions", "permissions.p7s"}};
    std::string missing;
    for (const File& f : files) {
        std::string& path = *f.path;
        if (path.empty()) {
            if (r.enclave.empty())
                return Status::BadInput(where + "." + f.key + " is needed (or " + where +
                                        ".enclave, a folder made by scripts/make-keystore)");
            path = (fs::path(r.enclave) / f.enclave_name).string();
        } else if (!r.enclave.empty() && fs::path(path).is_relative()) {
            path = (fs::path(r.enclave) / path).string();
        }
        std::error_code ec;
        if (!fs::is_regular_file(path, ec))
            missing += (missing.empty() ? "" : ", ") + std::string(f.key) + " " + path;
    }
    // The revocation list is optional: named, it must exist; else the enclave's, if any.
    std::error_code ec;
    if (r.identity_crl.empty()) {
        const fs::path crl = fs::path(r.enclave) / "crl.pem";
        if (!r.enclave.empty() && fs::is_regular_file(crl, ec)) r.identity_crl = crl.string();
    } else {
        if (!r.enclave.empty() && fs::path(r.identity_crl).is_relative())
            r.identity_crl = (fs::path(r.enclave) / r.identity_crl).string();
        if (!fs::is_regular_file(r.identity_crl, ec))
            missing +=
                (missing.empty() ? "" : ", ") + std::string("identity_crl ") + r.identity_crl;
    }
    if (!missing.empty())
        return Status::BadInput(where + ": missing file(s): " + missing +
                                " (make them with scripts/make-keystore)");
    // Fast DDS takes absolute file:// URIs only.
    for (const File& f : files) *f.path = fs::absolute(*f.path).lexically_normal().string();
    if (!r.identity_crl.empty())
        r.identity_crl = fs::absolute(r.identity_crl).lexically_normal().string();
    return r;
}

void ApplySecurity(const SecurityConfig& s, eprosima::fastdds::dds::DomainParticipantQos& qos) {
    if (!s.enabled) return;
    auto& p = qos.properties().properties();
    auto add = [&p](const std::string& name, const std::string& value) {
        p.emplace_back(name, value);
    };
    auto uri = [](const std::string& path) { return "file://" + path; };
    add("dds.sec.auth.plugin", "builtin.PKI-DH");
    add("dds.sec.auth.builtin.PKI-DH.identity_ca", uri(s.identity_ca));
    add("dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(s.certificate));
    add("dds.sec.auth.builtin.PKI-DH.private_key", uri(s.private_key));
    if (!s.identity_crl.empty())
        add("dds.sec.auth.builtin.PKI-DH.identity_crl", uri(s.identity_crl));
    add("dds.sec.access.plugin", "builtin.Access-Permissions");
    add("dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(s.permissions_ca));
    add("dds.sec.access.builtin.Access-Permissions.governance", uri(s.governance));
    add("dds.sec.access.builtin.Access-Permissions.permissions", uri(s.permissions));
    add("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace coral::dds
