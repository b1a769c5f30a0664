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

// A 12-bit camera in mono16 (values 0..4095): with image_bit_depth 12 the full scale maps to 255 (value * 255 /
// 4095, rounded; above 4095 saturates); with the default 16 the top byte leaves it dark (4095 / 256 = 16).
TEST(ToMono8, TwelveBitMono16FillsTheEightBitRange) {
  std::string reason;
  const std::vector<uint16_t> v = {0, 1000, 2048, 4095, 5000};
  std::vector<uint8_t> le, be;
  for (uint16_t x : v) {
    le.insert(le.end(), {static_cast<uint8_t>(x & 0xFF), static_cast<uint8_t>(x >> 8)});
    be.insert(be.end(), {static_cast<uint8_t>(x >> 8), static_cast<uint8_t>(x & 0xFF)});
  }
  const cv::Mat a = toMono8(raw(le, 5, 1, "mono16", 10, false), &reason, 12);
  const cv::Mat b = toMono8(raw(be, 5, 1, "mono16", 10, true), &reason, 12);
  const cv::Mat top = toMono8(raw(le, 5, 1, "mono16", 10, false), &reason);
  ASSERT_FALSE(a.empty()) << reason;
  ASSERT_FALSE(b.empty()) << reason;
  const int want[5] = {0, 62, 128, 255, 255};  // 1000 * 255 / 4095 = 62.3, 2048 -> 127.5
  for (int c = 0; c < 5; ++c) {
    EXPECT_EQ(a.at<uint8_t>(0, c), want[c]) << "value " << v[c];
    EXPECT_EQ(b.at<uint8_t>(0, c), want[c]) << "value " << v[c];
  }
  double lo, hi;
  cv::minMaxLoc(a(cv::Rect(0, 0, 4, 1)), &lo, &hi);
  cv::minMaxLoc(top(cv::Rect(0, 0, 4, 1)), nullptr, &hi);
  std::printf("12-bit 0..4095 -> %.0f..%.0f with image_bit_depth 12, 0..%.0f with 16 (top byte)\n", lo,
              static_cast<double>(a.at<uint8_t>(0, 3)), hi);
  EXPECT_EQ(top.at<uint8_t>(0, 3), 16);  // 4095 / 256 = 15.996: the old, dark result
  // 10 bits: 1023 -> 255, 512 -> 128.
  const std::vector<uint8_t> ten = {0xFF, 0x03, 0x00, 0x02};
  const cv::Mat t = toMono8(raw(ten, 2, 1, "16UC1", 4, false), &reason, 10);
  ASSERT_FALSE(t.empty()) << reason;
  EXPECT_EQ(t.at<uint8_t>(0, 0), 255);
  EXPECT_EQ(t.at<uint8_t>(0, 1), 128);
  EXPECT_TRUE(toMono8(raw(le, 5, 1, "mono16", 10, false), &reason, 7).empty());
  EXPECT_TRUE(contains(reason, "bit depth 7")) << reason;
}

// 8-bit data ignore the bit depth: mono8 stays a view of the caller's buffer, values untouched.
TEST(ToMono8, EightBitImagesIgnoreTheBitDepth) {
  std::string reason;
  const std::vector<uint8_t> buf = {0, 17, 128, 255};
  const cv::Mat m = toMono8(raw(buf, 4, 1, "mono8", 4), &reason, 12);
  ASSERT_FALSE(m.empty()) << reason;
  EXPECT_EQ(m.data, buf.data());
  for (int c = 0; c < 4; ++c) EXPECT_EQ(m.at<uint8_t>(0, c), buf[c]);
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
