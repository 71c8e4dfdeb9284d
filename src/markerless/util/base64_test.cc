#include "markerless/util/base64.h"

#include <gtest/gtest.h>

namespace markerless {
namespace {

// RFC 4648 section 10's test vectors, and back.
TEST(Base64, Rfc4648VectorsRoundTrip) {
  const std::pair<const char*, const char*> vectors[] = {
      {"", ""},         {"f", "Zg=="},         {"fo", "Zm8="},        {"foo", "Zm9v"},
      {"foob", "Zm9vYg=="}, {"fooba", "Zm9vYmE="}, {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, encoded] : vectors) {
    EXPECT_EQ(EncodeBase64(plain), encoded);
    std::string decoded;
    ASSERT_TRUE(DecodeBase64(encoded, &decoded)) << encoded;
    EXPECT_EQ(decoded, plain);
  }
  std::string all;
  for (int c = 0; c < 256; ++c) all.push_back(static_cast<char>(c));
  std::string decoded;
  ASSERT_TRUE(DecodeBase64(EncodeBase64(all), &decoded));
  EXPECT_EQ(decoded, all);
}

TEST(Base64, RefusesMalformedText) {
  std::string bytes;
  EXPECT_FALSE(DecodeBase64("Zm9", &bytes));       // not a multiple of 4
  EXPECT_FALSE(DecodeBase64("Zm9v!A==", &bytes));  // outside the alphabet
  EXPECT_FALSE(DecodeBase64("Z=9v", &bytes));      // padding in the middle
  EXPECT_FALSE(DecodeBase64("Zg==Zm9v", &bytes));  // padding before the end
}

}  // namespace
}  // namespace markerless
