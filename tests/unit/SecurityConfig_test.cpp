// DDS Security configuration (docs/security.md): the enclave's six files resolved and missing
// ones named, the server's `security:` section and its bad values, and the MapAuthorizer's
// admin check on the authenticated GUID prefix.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "idl/dds/Security.hpp"
#include "server/MapAuthorizer.hpp"
#include "server/ServerConfig.hpp"

namespace coral {
namespace {

namespace fs = std::filesystem;

const char* const kEnclaveFiles[] = {
    "identity_ca.cert.pem",    "cert.pem",       "key.pem",
    "permissions_ca.cert.pem", "governance.p7s", "permissions.p7s"};

struct TempDir {
    fs::path path = fs::temp_directory_path() / ("coral_seccfg_" + std::to_string(::getpid()));
    TempDir() {
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() { fs::remove_all(path); }
};

fs::path MakeEnclave(const fs::path& dir, bool with_key = true) {
    fs::create_directories(dir);
    for (const char* name : kEnclaveFiles) {
        if (!with_key && std::string(name) == "key.pem") continue;
        std::ofstream(dir / name) << "x";
    }
    return dir;
}

// An enabled config of a complete enclave `name` in `tmp`, resolved.
Result<dds::SecurityConfig> ResolvedEnclave(const TempDir& tmp, const std::string& name) {
    dds::SecurityConfig c;
    c.enabled = true;
    c.enclave = MakeEnclave(tmp.path / name).string();
    return dds::ResolveSecurityFiles(c);
}

TEST(SecurityConfig, DisabledIsLeftAlone) {
    dds::SecurityConfig c;
    c.enclave = "/nowhere";
    auto r = dds::ResolveSecurityFiles(c);
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(r->certificate.empty());
}

TEST(SecurityConfig, TheEnclaveGivesEveryFile) {
    TempDir tmp;
    auto r = ResolvedEnclave(tmp, "robot");
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->certificate, (tmp.path / "robot" / "cert.pem").string());
    EXPECT_EQ(r->private_key, (tmp.path / "robot" / "key.pem").string());
    EXPECT_EQ(r->governance, (tmp.path / "robot" / "governance.p7s").string());
    EXPECT_EQ(r->permissions, (tmp.path / "robot" / "permissions.p7s").string());
    EXPECT_TRUE(fs::path(r->identity_ca).is_absolute());
}

TEST(SecurityConfig, MissingFilesAreNamed) {
    TempDir tmp;
    dds::SecurityConfig c;
    c.enabled = true;
    c.enclave = MakeEnclave(tmp.path / "robot", /*with_key=*/false).string();
    c.permissions = "other.p7s";  // relative: inside the enclave, and absent
    auto r = dds::ResolveSecurityFiles(c);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
    EXPECT_NE(r.status().message().find("private_key " + (tmp.path / "robot/key.pem").string()),
              std::string::npos)
        << r.status().message();
    EXPECT_NE(r.status().message().find("other.p7s"), std::string::npos) << r.status().message();

    dds::SecurityConfig bare;
    bare.enabled = true;
    auto none = dds::ResolveSecurityFiles(bare);
    ASSERT_FALSE(none.ok());
    EXPECT_NE(none.status().message().find("security.identity_ca"), std::string::npos);
}

TEST(SecurityConfig, TheRevocationListIsOptionalButMustExistWhenNamed) {
    TempDir tmp;
    dds::SecurityConfig c;
    c.enabled = true;
    c.enclave = MakeEnclave(tmp.path / "robot").string();
    auto none = dds::ResolveSecurityFiles(c);
    ASSERT_TRUE(none.ok()) << none.status().ToString();
    EXPECT_TRUE(none->identity_crl.empty());
    std::ofstream(tmp.path / "robot" / "crl.pem") << "x";  // make-keystore --revoke's file
    auto found = dds::ResolveSecurityFiles(c);
    ASSERT_TRUE(found.ok());
    EXPECT_EQ(fs::path(found->identity_crl), tmp.path / "robot" / "crl.pem");
    eprosima::fastdds::dds::DomainParticipantQos qos;
    dds::ApplySecurity(*found, qos);
    std::map<std::string, std::string> props;
    for (const auto& p : qos.properties().properties()) props[p.name()] = p.value();
    EXPECT_EQ(props["dds.sec.auth.builtin.PKI-DH.identity_crl"], "file://" + found->identity_crl);
    c.identity_crl = "revoked.pem";
    auto missing = dds::ResolveSecurityFiles(c);
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.status().message().find("identity_crl"), std::string::npos)
        << missing.status().message();
}

TEST(SecurityConfig, AppliesTheBuiltinPlugins) {
    TempDir tmp;
    auto r = ResolvedEnclave(tmp, "robot");
    ASSERT_TRUE(r.ok());
    eprosima::fastdds::dds::DomainParticipantQos qos;
    dds::ApplySecurity(*r, qos);
    std::map<std::string, std::string> props;
    for (const auto& p : qos.properties().properties()) props[p.name()] = p.value();
    EXPECT_EQ(props["dds.sec.auth.plugin"], "builtin.PKI-DH");
    EXPECT_EQ(props["dds.sec.access.plugin"], "builtin.Access-Permissions");
    EXPECT_EQ(props["dds.sec.crypto.plugin"], "builtin.AES-GCM-GMAC");
    EXPECT_EQ(props["dds.sec.auth.builtin.PKI-DH.identity_certificate"],
              "file://" + (tmp.path / "robot" / "cert.pem").string());
    EXPECT_EQ(props["dds.sec.access.builtin.Access-Permissions.governance"],
              "file://" + (tmp.path / "robot" / "governance.p7s").string());
}

std::string WriteYaml(const fs::path& dir, const std::string& security) {
    const fs::path path = dir / "server.yaml";
    std::ofstream(path) << "model: m.pt\n" << security;
    return path.string();
}

TEST(SecurityConfig, ServerYamlReadsTheSection) {
    TempDir tmp;
    const fs::path enclave = MakeEnclave(tmp.path / "server");
    auto c = server::LoadServerConfig(
        WriteYaml(tmp.path, "security: {enabled: true, enclave: " + enclave.string() +
                                ", admin_subjects: ['CN=coral-admin,O=CORAL']}\n"));
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_TRUE(c->security.dds.enabled);
    EXPECT_EQ(c->security.admin_subjects.at(0), "CN=coral-admin,O=CORAL");
    EXPECT_TRUE(server::ValidateServerConfig(*c).ok());
    // Off by default.
    auto plain = server::LoadServerConfig(WriteYaml(tmp.path, ""));
    ASSERT_TRUE(plain.ok());
    EXPECT_FALSE(plain->security.dds.enabled);
}

TEST(SecurityConfig, ServerYamlBadValuesAreNamed) {
    TempDir tmp;
    auto check = [&](const std::string& security, const std::string& needle) {
        auto c = server::LoadServerConfig(WriteYaml(tmp.path, security));
        Status s = c.ok() ? server::ValidateServerConfig(*c) : c.status();
        EXPECT_EQ(s.code(), StatusCode::kBadInput) << security;
        EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
    };
    check("security: {enabled: true, enclave: " + (tmp.path / "none").string() + "}\n",
          "certificate " + (tmp.path / "none/cert.pem").string());
    check("security: {admin_subjects: ['CN=a']}\n", "security.admin_subjects needs");
    const std::string enclave = MakeEnclave(tmp.path / "server").string();
    check("security: {enabled: true, enclave: " + enclave + ", admin_subjects: ['coral-admin']}\n",
          "KEY=VALUE");
    check("security: {enabled: yes please}\n", "security.enabled");
    check("security: {enclave_dir: x}\n", "security.enclave_dir");
}

server::MapJob JobFrom(server::MapOp op, const std::array<uint8_t, 6>& prefix) {
    server::MapJob job;
    job.op = op;
    job.peer = "test-peer";
    std::copy(prefix.begin(), prefix.end(), job.peer_prefix.begin());
    job.peer_prefix[6] = 0x42;  // the rest of a prefix is the participant's own
    return job;
}

TEST(MapAuthorizer, OnlyAdminPrefixesChangeTheMap) {
    auto admin = server::AuthenticatedPrefixOf("CN=coral-admin,O=CORAL");
    auto robot = server::AuthenticatedPrefixOf("CN=robot-1,O=CORAL");
    ASSERT_TRUE(admin.ok() && robot.ok());
    EXPECT_NE(*admin, *robot);
    EXPECT_EQ((*admin)[0] & 0x80, 0x80);  // PKI-DH's mark of a certificate-derived prefix
    auto authorize = server::AdminsOnly({"CN=coral-admin,O=CORAL"},
                                        server::AllowOperations({"load", "save", "info"}));
    ASSERT_TRUE(authorize.ok());
    using server::MapOp;
    EXPECT_TRUE((*authorize)(JobFrom(MapOp::kLoad, *admin)).ok());
    EXPECT_TRUE((*authorize)(JobFrom(MapOp::kSave, *admin)).ok());
    // Still the operations list behind it.
    EXPECT_EQ((*authorize)(JobFrom(MapOp::kAddCurrent, *admin)).code(), StatusCode::kDenied);
    for (MapOp op : {MapOp::kLoad, MapOp::kSave, MapOp::kAddCurrent}) {
        Status s = (*authorize)(JobFrom(op, *robot));
        EXPECT_EQ(s.code(), StatusCode::kDenied) << ToString(op);
        EXPECT_NE(s.message().find("CN=coral-admin,O=CORAL"), std::string::npos);
        EXPECT_NE(s.message().find("test-peer"), std::string::npos);
    }
    EXPECT_TRUE((*authorize)(JobFrom(MapOp::kInfo, *robot)).ok());
    // No admins: nobody changes the map.
    auto locked = server::AdminsOnly({}, server::AllowOperations({"load", "info"}));
    ASSERT_TRUE(locked.ok());
    EXPECT_EQ((*locked)(JobFrom(MapOp::kLoad, *admin)).code(), StatusCode::kDenied);
    EXPECT_FALSE(server::AdminsOnly({"CN=a,bad"}, server::AllowOperations({})).ok());
    EXPECT_FALSE(server::AuthenticatedPrefixOf("CN=a\\,b").ok());
    EXPECT_FALSE(server::AuthenticatedPrefixOf("NOTANATTR=x").ok());
}

}  // namespace
}  // namespace coral
