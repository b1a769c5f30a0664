// toMono8 (image_conversion.h): every supported encoding, both byte orders of mono16, and the refusals.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "vins_core/image_conversion.h"

using vins_core::RawImage;
using vins_core::toMono8;

namespace {

RawImage raw(const std::vector<uint8_t>& buf, int w, int h, const std::string& enc, size_t step,
             bool big_endian = false) {
  RawImage r;
  r.width = w;
  r.height = h;
  r.encoding = enc;
  r.step = step;
  r.is_bigendian = big_endian;
  r.data = buf.data();
  r.size = buf.size();
  return r;
}

bool contains(const std::string& s, const std::string& words) { return s.find(words) != std::string::npos; }

}  // namespace

TEST(ToMono8, Mono8IsAViewAndColourIsConvertedInTheRightChannelOrder) {
  std::string reason;
  std::vector<uint8_t> mono(4 * 3, 7);
  const cv::Mat m = toMono8(raw(mono, 4, 3, "mono8", 4), &reason);
  ASSERT_FALSE(m.empty()) << reason;
  EXPECT_EQ(m.data, mono.data());  // no copy
  // Pure red in rgb8 bytes: grey = 0.299 * 255 = 76; the same bytes read as bgr8 are pure blue: 0.114 * 255 = 29.
  std::vector<uint8_t> red;
  for (int i = 0; i < 6; ++i) red.insert(red.end(), {255, 0, 0});
  const cv::Mat g_rgb = toMono8(raw(red, 3, 2, "rgb8", 9), &reason);
  const cv::Mat g_bgr = toMono8(raw(red, 3, 2, "bgr8", 9), &reason);
  ASSERT_EQ(g_rgb.type(), CV_8UC1);
  EXPECT_EQ(g_rgb.at<uint8_t>(1, 2), 76);
  EXPECT_EQ(g_bgr.at<uint8_t>(1, 2), 29);
  std::vector<uint8_t> rgba;
  for (int i = 0; i < 6; ++i) rgba.insert(rgba.end(), {255, 0, 0, 10});
  EXPECT_EQ(toMono8(raw(rgba, 3, 2, "rgba8", 12), &reason).at<uint8_t>(0, 0), 76);
  EXPECT_EQ(toMono8(raw(rgba, 3, 2, "bgra8", 12), &reason).at<uint8_t>(0, 0), 29);
}

TEST(ToMono8, SixteenBitKeepsTheTopByteInEitherByteOrder) {
  std::string reason;
  // 0xAB12 = 43794 -> 43794 / 256 = 171.07 -> 171 (0xAB).
  std::vector<uint8_t> le = {0x12, 0xAB, 0x12, 0xAB}, be = {0xAB, 0x12, 0xAB, 0x12};
  const cv::Mat a = toMono8(raw(le, 2, 1, "mono16", 4, false), &reason);
  const cv::Mat b = toMono8(raw(be, 2, 1, "16UC1", 4, true), &reason);
  ASSERT_FALSE(a.empty()) << reason;
  ASSERT_FALSE(b.empty()) << reason;
  EXPECT_EQ(a.at<uint8_t>(0, 1), 0xAB);
  EXPECT_EQ(b.at<uint8_t>(0, 1), 0xAB);
  EXPECT_EQ(be[0], 0xAB);  // the caller's buffer was not swapped in place
}

TEST(ToMono8, RefusesUnknownEncodingsAndBuffersThatDoNotFit) {
  std::string reason;
  std::vector<uint8_t> buf(100, 0);
  EXPECT_TRUE(toMono8(raw(buf, 4, 4, "32FC1", 16), &reason).empty());
  EXPECT_TRUE(contains(reason, "unsupported encoding '32FC1'")) << reason;
  EXPECT_TRUE(toMono8(raw(buf, 4, 4, "bayer_rggb8", 4), &reason).empty());
  EXPECT_TRUE(contains(reason, "bayer_rggb8")) << reason;
  EXPECT_TRUE(toMono8(raw(buf, 10, 4, "rgb8", 10), &reason).empty());  // 10 px x 3 bytes > step 10
  EXPECT_TRUE(contains(reason, "step 10 bytes is less than")) << reason;
  EXPECT_TRUE(toMono8(raw(buf, 10, 20, "mono8", 10), &reason).empty());  // 200 bytes needed, 100 given
  EXPECT_TRUE(contains(reason, "data holds 100 bytes, 200 needed")) << reason;
  EXPECT_TRUE(toMono8(raw(buf, 0, 4, "mono8", 0), &reason).empty());
  EXPECT_TRUE(contains(reason, "empty image")) << reason;
}
