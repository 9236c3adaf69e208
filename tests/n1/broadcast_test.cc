// Broadcast encode/decode for every subset of items, both layouts; sizes and errors.
#include <gtest/gtest.h>

#include "common/n1/broadcast.h"
#include "common/n1/example_broadcast.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"

namespace kestrel::n1 {
namespace {


// What survives the older layout: no time ns/sync, no gimbal flags, no control mode.
Broadcast pre31_view(Broadcast b) {
  if (b.time) b.time->ns = 0, b.time->sync_flag = 0;
  if (b.gimbal) b.gimbal->flags = 0;
  if (b.control_info) b.control_info->mode = 0;
  return b;
}

TEST(N1Broadcast, FullM100FrameIs142Bytes) {
  DataBuffer data;
  ASSERT_TRUE(encode(example_full_broadcast(), BroadcastLayout::kM100, data));
  EXPECT_EQ(data.size(), 126u);
  EXPECT_EQ(broadcast_data_len(kBroadcastAllItems, BroadcastLayout::kM100), 126u);
  auto frame = encode_frame(FrameParams{}, data.bytes());
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->size(), 142u);
  EXPECT_EQ(broadcast_data_len(kBroadcastAllItems, BroadcastLayout::kM100Pre31), 126u - 5u - 1u - 1u);
}

TEST(N1Broadcast, ItemSizes) {
  const size_t m100[] = {9, 16, 12, 13, 12, 25, 6, 12, 13, 1, 1, 2};
  const size_t pre31[] = {4, 16, 12, 13, 12, 25, 6, 12, 12, 1, 1, 1};
  for (size_t i = 0; i < kBroadcastItemCount; ++i) {
    EXPECT_EQ(item_size(static_cast<BroadcastItem>(i), BroadcastLayout::kM100), m100[i]) << i;
    EXPECT_EQ(item_size(static_cast<BroadcastItem>(i), BroadcastLayout::kM100Pre31), pre31[i]) << i;
  }
}

TEST(N1Broadcast, EverySubsetRoundTripsInBothLayouts) {
  const Broadcast full = example_full_broadcast();
  for (BroadcastLayout layout : {BroadcastLayout::kM100, BroadcastLayout::kM100Pre31}) {
    for (uint32_t mask = 0; mask <= kBroadcastAllItems; ++mask) {
      Broadcast b = full;
      b.keep_only(static_cast<uint16_t>(mask));
      ASSERT_EQ(b.presence(), mask);
      DataBuffer data;
      ASSERT_TRUE(encode(b, layout, data));
      ASSERT_EQ(data.size(), broadcast_data_len(static_cast<uint16_t>(mask), layout));
      auto d = decode_broadcast(data.bytes(), layout);
      ASSERT_TRUE(d) << d.message();
      const Broadcast expected = layout == BroadcastLayout::kM100 ? b : pre31_view(b);
      ASSERT_EQ(*d, expected) << "mask " << mask << " layout " << layout_name(layout);
      // The wrong layout must not silently decode the same frame when a layout-dependent item is in.
      const BroadcastLayout other =
          layout == BroadcastLayout::kM100 ? BroadcastLayout::kM100Pre31 : BroadcastLayout::kM100;
      const bool dependent = mask & ((1u << 0) | (1u << 8) | (1u << 11));
      EXPECT_EQ(decode_broadcast(data.bytes(), other).ok(), !dependent) << mask;
    }
  }
}

TEST(N1Broadcast, WrongLengthsAreClearErrors) {
  DataBuffer data;
  ASSERT_TRUE(encode(example_full_broadcast(), BroadcastLayout::kM100, data));
  Bytes bytes = data.to_vector();
  bytes.pop_back();
  auto d = decode_broadcast(bytes, BroadcastLayout::kM100);
  ASSERT_FALSE(d);
  EXPECT_NE(d.message().find("125 bytes"), std::string::npos) << d.message();
  EXPECT_NE(d.message().find("126"), std::string::npos) << d.message();
  bytes.push_back(0);
  bytes.push_back(0);
  EXPECT_FALSE(decode_broadcast(bytes, BroadcastLayout::kM100));
  EXPECT_FALSE(decode_broadcast(Bytes{0x02, 0x00, 0x00}, BroadcastLayout::kM100));
  EXPECT_FALSE(decode_broadcast(Bytes{0x01, 0x03, 0x00, 0x00}, BroadcastLayout::kM100));
  auto reserved = decode_broadcast(Bytes{0x02, 0x00, 0x00, 0x10}, BroadcastLayout::kM100);
  ASSERT_FALSE(reserved);
  EXPECT_NE(reserved.message().find("bits 12-15"), std::string::npos);
  EXPECT_TRUE(decode_broadcast(Bytes{0x02, 0x00, 0x00, 0x00}, BroadcastLayout::kM100));
}

TEST(N1Broadcast, LayoutFromVersion) {
  EXPECT_EQ(layout_for_firmware(kM100FirmwareVersion), BroadcastLayout::kM100);
  EXPECT_EQ(layout_for_firmware(make_version(3, 1, 0, 0)), BroadcastLayout::kM100);
  EXPECT_EQ(layout_for_firmware(make_version(3, 0, 99, 0)), BroadcastLayout::kM100Pre31);
  EXPECT_EQ(layout_for_firmware(make_version(2, 3, 10, 0)), BroadcastLayout::kM100Pre31);
  EXPECT_EQ(*firmware_from_version_name("SDK-v1.0 BETA M100-03.01.10.00"), 0x03010A00u);
  EXPECT_EQ(*firmware_from_version_name("SDK-v1.0 BETA M100-03.01.01.00"), 0x03010100u);
  EXPECT_EQ(*layout_from_version_name("SDK-v1.0 BETA M100-02.03.10.00"), BroadcastLayout::kM100Pre31);
  EXPECT_EQ(*layout_from_version_name("SDK-v1.0 BETA M100-03.01.10.00"), BroadcastLayout::kM100);
  EXPECT_FALSE(layout_from_version_name("SDK-v1.0 BETA A3-03.02.00.00"));
  EXPECT_FALSE(layout_from_version_name("SDK-v1.0 BETA N3-03.02.00.00"));
  EXPECT_FALSE(layout_from_version_name("hello"));
  EXPECT_FALSE(firmware_from_version_name("M100-03.01"));
  EXPECT_FALSE(firmware_from_version_name("M100-03.01.10.999"));
  EXPECT_EQ(m100_version_name(kM100FirmwareVersion), "SDK-v1.0 BETA M100-03.01.10.00");
  EXPECT_EQ(*firmware_from_version_name(m100_version_name(0x02030A00)), 0x02030A00u);
}

}  // namespace
}  // namespace kestrel::n1
