#include "common/net/auth.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "common/util/check.h"
#include "common/util/hash.h"

namespace zc::net {
namespace {

namespace fs = std::filesystem;

class TokenFile : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() / ("zc_net_auth_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& contents) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << contents;
    return path;
  }
  static std::string ErrorOf(const std::string& path) {
    try {
      ReadTokenFile(path);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  }
  fs::path dir_;
};

TEST_F(TokenFile, SurroundingWhitespaceIsIgnored) {
  EXPECT_EQ(ReadTokenFile(Write("t1", "s3cret")), "s3cret");
  EXPECT_EQ(ReadTokenFile(Write("t2", "  \t s3cret\r\n\n")), "s3cret");
  EXPECT_EQ(ReadTokenFile(Write("t3", "\nin ner\n")), "in ner");
}

TEST_F(TokenFile, MissingEmptyOrHugeFileNamesTheFile) {
  const std::string missing = (dir_ / "absent").string();
  EXPECT_NE(ErrorOf(missing).find(missing), std::string::npos) << ErrorOf(missing);
  const std::string empty = Write("empty", "");
  EXPECT_NE(ErrorOf(empty).find(empty), std::string::npos);
  EXPECT_NE(ErrorOf(empty).find("empty"), std::string::npos);
  const std::string blank = Write("blank", " \n\t\n");
  EXPECT_NE(ErrorOf(blank).find("empty"), std::string::npos) << ErrorOf(blank);
  const std::string huge = Write("huge", std::string(kMaxTokenFileBytes + 1, 'x'));
  EXPECT_NE(ErrorOf(huge).find(huge), std::string::npos) << ErrorOf(huge);
  EXPECT_NE(ErrorOf(dir_.string()).find("directory"), std::string::npos);
}

TEST(Auth, NoncesAreFresh) {
  EXPECT_NE(MakeNonce(), MakeNonce());
  EXPECT_EQ(MakeChallenge(MakeNonce()).nonce().size(), kNonceBytes);
}

TEST(Auth, DigestIsHmacSha256OfNonceRoleName) {
  Nonce nonce;
  for (size_t i = 0; i < nonce.size(); ++i) nonce[i] = static_cast<uint8_t>(i);
  // Python: hmac.new(b"s3cret", bytes(range(32)) + b"\x01" + b"worker-1", "sha256").
  EXPECT_EQ(ToHex(ComputeAuthDigest("s3cret", nonce, proto::ROLE_WORKER, "worker-1")),
            "d474752bdded48ad18450e23a6e44b976331e0704332f744cb9f753a0d8efdfe");
}

TEST(Auth, CorrectSecretPasses) {
  const Nonce nonce = MakeNonce();
  const auto response = AnswerChallenge("s3cret", MakeChallenge(nonce), proto::ROLE_WORKER, "w1");
  EXPECT_EQ(response.name(), "w1");
  EXPECT_EQ(response.role(), proto::ROLE_WORKER);
  EXPECT_EQ(response.hmac().size(), kAuthDigestBytes);
  EXPECT_EQ(response.hmac().find("s3cret"), std::string::npos);
  EXPECT_TRUE(VerifyAuthResponse("s3cret", nonce, response));
}

TEST(Auth, WrongSecretFails) {
  const Nonce nonce = MakeNonce();
  const auto response = AnswerChallenge("guess", MakeChallenge(nonce), proto::ROLE_CLIENT, "c");
  EXPECT_FALSE(VerifyAuthResponse("s3cret", nonce, response));
}

TEST(Auth, ReplayToANewNonceFails) {
  const Nonce old_nonce = MakeNonce();
  const auto recorded =
      AnswerChallenge("s3cret", MakeChallenge(old_nonce), proto::ROLE_WORKER, "w1");
  ASSERT_TRUE(VerifyAuthResponse("s3cret", old_nonce, recorded));
  EXPECT_FALSE(VerifyAuthResponse("s3cret", MakeNonce(), recorded));
}

TEST(Auth, ResponseIsBoundToRoleAndName) {
  const Nonce nonce = MakeNonce();
  const auto response = AnswerChallenge("s3cret", MakeChallenge(nonce), proto::ROLE_WORKER, "w1");
  auto renamed = response;
  renamed.set_name("w2");
  EXPECT_FALSE(VerifyAuthResponse("s3cret", nonce, renamed));
  auto promoted = response;
  promoted.set_role(proto::ROLE_CLIENT);
  EXPECT_FALSE(VerifyAuthResponse("s3cret", nonce, promoted));
  auto unspecified = AnswerChallenge("s3cret", MakeChallenge(nonce), proto::ROLE_UNSPECIFIED, "");
  EXPECT_FALSE(VerifyAuthResponse("s3cret", nonce, unspecified));
  auto truncated = response;
  truncated.set_hmac(response.hmac().substr(0, 16));
  EXPECT_FALSE(VerifyAuthResponse("s3cret", nonce, truncated));
  EXPECT_FALSE(VerifyAuthResponse("s3cret", nonce, proto::AuthResponse()));
}

TEST(Auth, MalformedChallengeIsAnError) {
  proto::Challenge challenge;
  challenge.set_nonce("short");
  EXPECT_THROW(AnswerChallenge("s3cret", challenge, proto::ROLE_WORKER, "w1"), Error);
}

}  // namespace
}  // namespace zc::net
