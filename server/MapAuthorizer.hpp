#pragma once
// Who may run which map operation (docs/security.md). The check runs before a map request is
// served, whatever the DDS governance and permissions let through, so a misconfigured
// governance cannot open LOAD, SAVE or ADD_CURRENT to a robot.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "common/core/Status.hpp"
#include "server/MapJob.hpp"

namespace coral::server {

using MapAuthorizer = std::function<Status(const MapJob&)>;

// Allows the operations named in the config (map_operations), denies the others.
MapAuthorizer AllowOperations(const std::vector<std::string>& operations);

// The first 6 bytes of the GUID prefix that Fast DDS's PKI-DH gives a participant authenticated
// with a certificate of this subject: 0x80 | the first 47 bits of SHA-256 over the DER subject
// (DDS Security 1.1 Sec. 9.3.3). PKI-DH refuses a peer whose prefix does not match its
// certificate, so the prefix of a request's writer names its authenticated subject.
// subject: RFC 2253 ("CN=coral-admin,O=CORAL"); BadInput when it does not parse.
Result<std::array<uint8_t, 6>> AuthenticatedPrefixOf(const std::string& subject);

// LOAD, SAVE and ADD_CURRENT only from a participant authenticated as one of `admin_subjects`
// (DENIED naming the subject list otherwise); INFO from any participant the permissions let in.
// Then `next`. Only meaningful with DDS Security on: without it GUID prefixes are not
// authenticated. BadInput for a subject that does not parse.
Result<MapAuthorizer> AdminsOnly(const std::vector<std::string>& admin_subjects,
                                 MapAuthorizer next);

}  // namespace coral::server
