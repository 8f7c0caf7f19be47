// The TensorBoard event writer, read back by an independent reader (tests/support/tfevents_reader.hpp)
// and against bytes worked out by hand from the protobuf and TFRecord definitions.
#include <gtest/gtest.h>

#include "core/crc32c.hpp"
#include "exp/tensorboard_writer.hpp"
#include "tests/support/tfevents_reader.hpp"

namespace sapps {
namespace {

TEST(TensorBoard, EventBytesByHand) {
  // step 3 (field 2, varint: 0x10 0x03); summary (field 5: 0x2A len) with one value:
  // tag "a" (0x0A 0x01 'a') and simple_value 1.0f (0x15 + 00 00 80 3F).
  const std::string e = TensorBoardWriter::event(0.0, 3, "", {{"a", 1.0}});
  const std::string want = std::string("\x09\0\0\0\0\0\0\0\0", 9) + "\x10\x03" + "\x2A\x0A" + "\x0A\x08" +
                           "\x0A\x01" "a" + std::string("\x15\0\0\x80\x3F", 5);
  EXPECT_EQ(e, want);
  // The record: length 8 bytes little-endian, masked CRC of them, data, masked CRC of the data.
  const std::string r = TensorBoardWriter::record("xyz");
  ASSERT_EQ(r.size(), 8u + 4u + 3u + 4u);
  EXPECT_EQ(r.substr(0, 8), std::string("\x03\0\0\0\0\0\0\0", 8));
  uint32_t crc;
  std::memcpy(&crc, r.data() + 15, 4);
  EXPECT_EQ(crc, masked_crc32c(crc32c("xyz", 3)));
}

TEST(TensorBoard, FileReadsBack) {
  const std::string path = testing::TempDir() + "/events.out.tfevents.test";
  {
    TensorBoardWriter w(path, 100.0);
    w.scalars(3200, 101.5, {{"test/coupling_mean", 0.1875}, {"loss/vf", 2.5}});
    w.scalars(6400, 102.5, {{"test/coupling_mean", 0.25}});
  }
  const auto events = test::read_tfevents(path);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0].file_version, "brain.Event:2");
  EXPECT_EQ(events[0].wall_time, 100.0);
  EXPECT_EQ(events[1].step, 3200);
  EXPECT_EQ(events[1].wall_time, 101.5);
  EXPECT_EQ(events[1].scalars.at("test/coupling_mean"), 0.1875f);
  EXPECT_EQ(events[1].scalars.at("loss/vf"), 2.5f);
  EXPECT_EQ(events[2].step, 6400);
  EXPECT_EQ(events[2].scalars.size(), 1u);
}

}  // namespace
}  // namespace sapps
