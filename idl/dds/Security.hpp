#pragma once
// DDS Security set-up shared by coral-server and the client library (docs/security.md): which
// identity, CA, governance and permissions files a participant uses, and how they become the
// Fast DDS builtin plugin properties (PKI-DH, Access-Permissions, AES-GCM-GMAC).
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <string>

#include "common/core/Status.hpp"

namespace coral::dds {

struct SecurityConfig {
    bool enabled = false;
    // An enclave folder made by scripts/make-keystore: cert.pem, key.pem, identity_ca.cert.pem,
    // permissions_ca.cert.pem, governance.p7s, permissions.p7s. A file named below overrides
    // the enclave's (relative names are taken inside the enclave).
    std::string enclave;
    std::string identity_ca;
    std::string certificate;
    std::string private_key;
    std::string permissions_ca;
    std::string governance;
    std::string permissions;
    // Optional: the identity CA's certificate revocation list (PEM; `scripts/make-keystore
    // --revoke` writes it into every enclave as crl.pem, which is used when this is empty). A
    // participant whose certificate it lists fails authentication.
    std::string identity_crl;
};

// The six paths filled in (from the enclave where not given) and checked, and identity_crl
// (the enclave's crl.pem when there is one): BadInput naming each missing file, or the key that
// names nothing. A disabled config is returned unchanged.
Result<SecurityConfig> ResolveSecurityFiles(const SecurityConfig& config,
                                            const std::string& where = "security");

// Adds the plugin properties of a resolved config to the participant QoS (no-op if disabled).
void ApplySecurity(const SecurityConfig& resolved,
                   eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace coral::dds
