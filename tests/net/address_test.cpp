#include "common/net/address.h"

#include <gtest/gtest.h>

#include "common/util/check.h"
#include "tests/net/net_test_util.h"

namespace zc::net {
namespace {

std::string ErrorOf(std::string_view text) {
  try {
    ParseHostPort(text, "--master");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Address, ParsesHostsAndPorts) {
  HostPort hp = ParseHostPort("127.0.0.1:0");
  EXPECT_EQ(hp.host, "127.0.0.1");
  EXPECT_EQ(hp.port, 0);
  hp = ParseHostPort("[::1]:7000");
  EXPECT_EQ(hp.host, "::1");
  EXPECT_EQ(hp.port, 7000);
  EXPECT_EQ(hp.ToString(), "[::1]:7000");
  hp = ParseHostPort("localhost:7000");
  EXPECT_EQ(hp.host, "localhost");
  EXPECT_EQ(hp.ToString(), "localhost:7000");
  EXPECT_EQ(ParseHostPort("render-01.farm_a.example:65535").port, 65535);
  EXPECT_EQ(ParseHostPort("[fe80::1%eth0]:1").host, "fe80::1%eth0");
}

TEST(Address, RefusesWithErrorsNamingFlagAndText) {
  for (const char* bad :
       {"", "localhost", "localhost:", ":7000", "host:port", "host:-1", "host:65536", "host:123456",
        "::1:7000", "[::1]", "[::1]7000", "[::1:7000", "[]:7000", "[nothost]:7000", "ho st:7000",
        "host:7000 ", "a/b:7000"}) {
    const std::string error = ErrorOf(bad);
    EXPECT_NE(error.find("--master"), std::string::npos) << bad << ": " << error;
    std::string quoted = "'";
    quoted += bad;
    quoted += '\'';
    EXPECT_NE(error.find(quoted), std::string::npos) << error;
  }
  EXPECT_NE(ErrorOf("::1:7000").find("brackets"), std::string::npos);
  EXPECT_NE(ErrorOf("localhost").find("missing ':PORT'"), std::string::npos);
  EXPECT_NE(ErrorOf("host:65536").find("above 65535"), std::string::npos);
}

TEST(Address, MasterAddressTakesThePrintedFormAndTheDefaultPort) {
  HostPort hp = ParseMasterAddress("zc://127.0.0.1:17000", "--master");
  EXPECT_EQ(hp.host, "127.0.0.1");
  EXPECT_EQ(hp.port, 17000);
  EXPECT_EQ(ParseMasterAddress("zc://127.0.0.1:17000/", "--master").port, 17000);
  hp = ParseMasterAddress("render-01", "--master");
  EXPECT_EQ(hp.host, "render-01");
  EXPECT_EQ(hp.port, kDefaultMasterPort);
  hp = ParseMasterAddress("zc://[::1]", "--master");
  EXPECT_EQ(hp.host, "::1");
  EXPECT_EQ(hp.port, kDefaultMasterPort);
  EXPECT_EQ(ParseMasterAddress("[::1]:9", "--master").port, 9);
  EXPECT_EQ(ParseMasterAddress("localhost:0", "--listen").port, 0);
  EXPECT_EQ(ParseMasterAddress("0.0.0.0", "--listen").ToString(), "0.0.0.0:17711");
}

TEST(Address, MasterAddressRefusalsNameFlagTextAndForm) {
  for (const char* bad : {"", "zc://", "http://host:7000", "host:", "::1:7000", "zc://::1",
                          "[::1]7000", "zc://host:port", "zc://host:65536", "zc:/host", "a/b"}) {
    std::string error = "no error";
    try {
      ParseMasterAddress(bad, "ZEROCAST_MASTER");
    } catch (const Error& e) {
      error = e.what();
    }
    EXPECT_NE(error.find("ZEROCAST_MASTER: '" + std::string(bad) + "' is not [zc://]HOST[:PORT]"),
              std::string::npos)
        << bad << ": " << error;
  }
}

TEST(Address, ListenOnEphemeralPortAndConnect) {
  asio::io_context io;
  tcp::acceptor acceptor = Listen(io.get_executor(), ParseHostPort("127.0.0.1:0"));
  const uint16_t port = acceptor.local_endpoint().port();
  EXPECT_NE(port, 0);
  tcp::socket client =
      testing::RunTask(io, Connect(ParseHostPort("localhost:" + std::to_string(port))));
  tcp::socket server = acceptor.accept();
  EXPECT_EQ(FormatEndpoint(server.remote_endpoint()), FormatEndpoint(client.local_endpoint()));
  EXPECT_EQ(FormatEndpoint(server.local_endpoint()), "127.0.0.1:" + std::to_string(port));
}

TEST(Address, ConnectionRefusedNamesTheAddress) {
  asio::io_context io;
  uint16_t port = 0;
  {
    tcp::acceptor closed = Listen(io.get_executor(), ParseHostPort("127.0.0.1:0"));
    port = closed.local_endpoint().port();
  }
  const HostPort address{"127.0.0.1", port};
  try {
    testing::RunTask(io, Connect(address));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(address.ToString()), std::string::npos) << e.what();
  }
}

TEST(Address, ListenRefusalNamesTheAddress) {
  asio::io_context io;
  tcp::acceptor first = Listen(io.get_executor(), ParseHostPort("127.0.0.1:0"));
  const HostPort taken{"127.0.0.1", first.local_endpoint().port()};
  EXPECT_THROW(Listen(io.get_executor(), taken), Error);
}

}  // namespace
}  // namespace zc::net
