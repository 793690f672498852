// TLS and tokens against real fovea-server and fovea-client processes (issue 10): the
// certificates are made here with the openssl tool, a throwaway CA and a server certificate
// for 127.0.0.1 and localhost, so nothing outside the test is trusted or needed.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "client/net/connection.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

void write_file(const fs::path& p, const std::string& content) {
    std::ofstream(p, std::ios::binary) << content;
}

struct ProcessRun {
    int code = -1;
    std::string out, err;
    double seconds = 0;
};

// Runs `binary args` under a 60 s cap (a hang fails the test, never blocks the suite).
ProcessRun run(const std::string& binary, const std::string& args) {
    TempDir tmp;
    const std::string cmd = "timeout 60 " + binary + " " + args + " </dev/null >" +
                            (tmp / "out").string() + " 2>" + (tmp / "err").string();
    const auto t0 = Clock::now();
    const int status = std::system(cmd.c_str());
    ProcessRun r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(tmp / "out"),
                 slurp(tmp / "err")};
    r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return r;
}

ProcessRun client(const std::string& args) { return run(FOVEA_CLIENT_PATH, args); }

void openssl(const std::string& args) {
    const std::string cmd = "openssl " + args + " >/dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

// A CA and a server certificate it signed, for 127.0.0.1 and localhost; and a second CA that
// signed nothing the server holds.
struct Certificates {
    TempDir dir;
    fs::path ca, other_ca, cert, key;
    Certificates() {
        ca = dir / "ca.pem", other_ca = dir / "other-ca.pem";
        cert = dir / "server.pem", key = dir / "server.key";
        const std::string ec = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes ";
        const std::string ca_ext =
            "-addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign ";
        openssl("req -x509 " + ec + ca_ext + "-days 2 -subj /CN=fovea-test-ca -keyout " +
                (dir / "ca.key").string() + " -out " + ca.string());
        openssl("req -x509 " + ec + ca_ext + "-days 2 -subj /CN=fovea-other-ca -keyout " +
                (dir / "other-ca.key").string() + " -out " + other_ca.string());
        openssl("req " + ec + "-subj /CN=localhost -keyout " + key.string() + " -out " +
                (dir / "server.csr").string());
        write_file(dir / "ext.cnf", "subjectAltName=DNS:localhost,IP:127.0.0.1\n");
        openssl("x509 -req -days 2 -in " + (dir / "server.csr").string() + " -CA " + ca.string() +
                " -CAkey " + (dir / "ca.key").string() + " -CAcreateserial -extfile " +
                (dir / "ext.cnf").string() + " -out " + cert.string());
    }
};

constexpr const char* token = "s3cret-token";

class Tls : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        s_certs = new Certificates();
        s_data = new TempDir();
        common::write_volume(
            common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:32")),
            *s_data / "sl32.nrrd");
        // The server's file ends in CR LF, the clients' in LF: the same token on both sides.
        write_file(*s_data / "server-token", std::string(token) + "\r\n");
        write_file(*s_data / "token", std::string(token) + "\n");
        const std::string data = s_data->path().string();
        s_tls = new ServerProcess(
            FOVEA_SERVER_PATH,
            {"--data", data, "--token-file", (*s_data / "server-token").string(), "--tls-cert",
             s_certs->cert.string(), "--tls-key", s_certs->key.string()});
        s_plain = new ServerProcess(FOVEA_SERVER_PATH, {"--data", data});
    }
    static void TearDownTestSuite() {
        delete s_plain;
        delete s_tls;
        delete s_data;
        delete s_certs;
    }
    static std::string server(const ServerProcess& s, const std::string& host = "127.0.0.1") {
        return "--server " + host + ":" + std::to_string(s.port());
    }
    static std::string tls_args(const fs::path& ca) {
        return " --tls --ca " + ca.string() + " --token-file " + (*s_data / "token").string();
    }
    static Certificates* s_certs;
    static TempDir* s_data;
    static ServerProcess* s_tls;
    static ServerProcess* s_plain;
};
Certificates* Tls::s_certs = nullptr;
TempDir* Tls::s_data = nullptr;
ServerProcess* Tls::s_tls = nullptr;
ServerProcess* Tls::s_plain = nullptr;

TEST_F(Tls, StreamsWithATokenAndEndsOnTheSameFinalFrameAsPlainTcp) {
    TempDir tls_out, plain_out;
    const std::string stream = " --dataset sl32 --fovea 16,16,16 --every 1s --out ";
    const ProcessRun a =
        client(server(*s_tls) + tls_args(s_certs->ca) + stream + tls_out.path().string());
    ASSERT_EQ(a.code, 0) << a.err;
    const ProcessRun b = client(server(*s_plain) + stream + plain_out.path().string());
    ASSERT_EQ(b.code, 0) << b.err;
    const std::string final_tls = slurp(tls_out / "final.png");
    ASSERT_FALSE(final_tls.empty());
    EXPECT_TRUE(final_tls == slurp(plain_out / "final.png")) << "final frames differ";
    EXPECT_NE(s_tls->log().find("over TLS"), std::string::npos) << s_tls->log();
}

TEST_F(Tls, TheCertificateNamesLocalhostTooAndListAndMapConnectOverTls) {
    const ProcessRun r = client("list " + server(*s_tls, "localhost") + tls_args(s_certs->ca));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("sl32"), std::string::npos) << r.out;
    // `map` gets through TLS and the token: the server itself refuses a lon/lat fovea for sl32.
    TempDir out;
    const ProcessRun m = client("map " + server(*s_tls) + tls_args(s_certs->ca) +
                                " --dataset sl32 --fovea 0,0 --out " + out.path().string());
    EXPECT_NE(m.code, 0);
    EXPECT_NE(m.err.find("a volume's fovea is a voxel index"), std::string::npos) << m.err;
}

TEST_F(Tls, AWrongTokenIsRefusedClearly) {
    write_file(*s_data / "wrong-token", "not-the-token\n");
    const ProcessRun r = client("list " + server(*s_tls) + " --tls --ca " + s_certs->ca.string() +
                                " --token-file " + (*s_data / "wrong-token").string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("wrong token"), std::string::npos) << r.err;
    const ProcessRun none =
        client("list " + server(*s_tls) + " --tls --ca " + s_certs->ca.string());
    EXPECT_EQ(none.code, 1);
    EXPECT_NE(none.err.find("needs a token"), std::string::npos) << none.err;
}

TEST_F(Tls, ACrTerminatedClientTokenFileWorks) {
    write_file(*s_data / "cr-token", std::string(token) + "\r");
    const ProcessRun r = client("list " + server(*s_tls) + " --tls --ca " + s_certs->ca.string() +
                                " --token-file " + (*s_data / "cr-token").string());
    EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(Tls, ACertificateFromAnotherCaFailsVerification) {
    const ProcessRun r = client("list " + server(*s_tls) + tls_args(s_certs->other_ca));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("TLS handshake with fovea-server at 127.0.0.1:"), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("certificate verification failed"), std::string::npos) << r.err;
    EXPECT_LT(r.seconds, 10);
}

TEST_F(Tls, APlainClientToATlsServerFailsFast) {
    const ProcessRun r = client("list " + server(*s_tls) + " --token-file " +
                                (*s_data / "token").string() + " --allow-plaintext-token");
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("TLS"), std::string::npos) << r.err;
    EXPECT_LT(r.seconds, 10) << "no hang";
    EXPECT_NE(s_tls->log().find("TLS handshake failed"), std::string::npos) << s_tls->log();
}

TEST_F(Tls, ATlsClientToAPlainServerFailsFast) {
    const ProcessRun r = client("list " + server(*s_plain) + " --tls --ca " + s_certs->ca.string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("TLS handshake with fovea-server at"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("plain TCP"), std::string::npos) << r.err;
    EXPECT_LT(r.seconds, 10) << "no hang";
}

TEST_F(Tls, AClientRefusesATokenOverPlainTcpWithoutTheFlag) {
    const ProcessRun r =
        client("list " + server(*s_plain) + " --token-file " + (*s_data / "token").string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("plain text"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--allow-plaintext-token"), std::string::npos) << r.err;
    const ProcessRun ca_only = client("list " + server(*s_plain) + " --ca " + s_certs->ca.string());
    EXPECT_EQ(ca_only.code, 2);
    EXPECT_NE(ca_only.err.find("needs --tls"), std::string::npos) << ca_only.err;
}

TEST_F(Tls, AnEmptyOrMissingTokenFileIsAUsageErrorNamingIt) {
    write_file(*s_data / "empty-token", "\n");
    for (const char* name : {"empty-token", "no-such-token"}) {
        const std::string path = (*s_data / name).string();
        const ProcessRun r = client("list " + server(*s_tls) + " --tls --ca " +
                                    s_certs->ca.string() + " --token-file " + path);
        EXPECT_EQ(r.code, 2) << name;
        EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
    }
}

TEST_F(Tls, AHostileClientNameIsLoggedEscaped) {
    auto c =
        client::Connection::connect("127.0.0.1", s_tls->port(), 5s, {true, s_certs->ca.string()});
    client::say_hello(*c, "evil\x1b[2J\nsession 999 from 10.0.0.1:1 opened", token);
    c->close();
    const std::string log = s_tls->log();
    EXPECT_NE(log.find("hello from evil\\x1B[2J\\nsession 999 from 10.0.0.1:1 opened"),
              std::string::npos)
        << log;
    EXPECT_EQ(log.find("\nsession 999"), std::string::npos) << "a forged line";
    EXPECT_EQ(log.find('\x1b'), std::string::npos) << "an escape sequence reached the log";
}

TEST_F(Tls, AConnectionGivesNetErrorOnAFailedVerification) {
    try {
        client::Connection::connect("127.0.0.1", s_tls->port(), 5s,
                                    {true, s_certs->other_ca.string()});
        ADD_FAILURE() << "the handshake passed with the wrong CA";
    } catch (const client::NetError& e) {
        EXPECT_NE(std::string(e.what()).find("certificate verification failed"), std::string::npos)
            << e.what();
    }
}

TEST(TlsServer, ATokenWithoutTlsNeedsTheFlag) {
    TempDir dir;
    write_file(dir / "token", "t\n");
    const ProcessRun r =
        run(FOVEA_SERVER_PATH, "--port 0 --token-file " + (dir / "token").string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("plain text"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--allow-plaintext-token"), std::string::npos) << r.err;

    // With the flag on both sides the token goes through in plain text.
    TempDir data;
    common::write_volume(common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:16")),
                         data / "sl16.nrrd");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string(), "--token-file",
                                             (dir / "token").string(), "--allow-plaintext-token"});
    const std::string at = "--server 127.0.0.1:" + std::to_string(server.port());
    const ProcessRun ok = client("list " + at + " --token-file " + (dir / "token").string() +
                                 " --allow-plaintext-token");
    EXPECT_EQ(ok.code, 0) << ok.err;
    EXPECT_NE(ok.out.find("sl16"), std::string::npos) << ok.out;
}

TEST(TlsServer, BadCertificateOrKeyFilesAreRefusedAtStartupNamingThem) {
    Certificates certs;
    TempDir dir;
    write_file(dir / "junk.pem", "not a certificate\n");
    const std::string junk = (dir / "junk.pem").string();
    const ProcessRun bad_cert =
        run(FOVEA_SERVER_PATH, "--port 0 --tls-cert " + junk + " --tls-key " + certs.key.string());
    EXPECT_EQ(bad_cert.code, 2);
    EXPECT_NE(bad_cert.err.find("--tls-cert " + junk), std::string::npos) << bad_cert.err;
    const ProcessRun bad_key =
        run(FOVEA_SERVER_PATH, "--port 0 --tls-cert " + certs.cert.string() + " --tls-key " + junk);
    EXPECT_EQ(bad_key.code, 2);
    EXPECT_NE(bad_key.err.find("--tls-key " + junk), std::string::npos) << bad_key.err;
    // A key of another certificate (the CA's) does not match.
    const std::string ca_key = (certs.dir / "ca.key").string();
    const ProcessRun mismatch = run(
        FOVEA_SERVER_PATH, "--port 0 --tls-cert " + certs.cert.string() + " --tls-key " + ca_key);
    EXPECT_EQ(mismatch.code, 2);
    EXPECT_NE(mismatch.err.find("--tls-key " + ca_key), std::string::npos) << mismatch.err;
    const ProcessRun half = run(FOVEA_SERVER_PATH, "--port 0 --tls-cert " + certs.cert.string());
    EXPECT_EQ(half.code, 2);
    EXPECT_NE(half.err.find("both or neither"), std::string::npos) << half.err;
}

}  // namespace
}  // namespace fovea::test
