#pragma once
// TensorBoard event files of scalars, written here without TensorFlow: TFRecord framing (length,
// masked CRC-32C of the length, the bytes, masked CRC-32C of the bytes) around protobuf `Event`
// messages, encoded by hand (only four fields are used):
//   Event   { double wall_time = 1; int64 step = 2; string file_version = 3; Summary summary = 5; }
//   Summary { repeated Value value = 1; }   Value { string tag = 1; float simple_value = 2; }
// `tensorboard --logdir RUN_DIR` reads them.
#include <cstdint>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace sapps {

class TensorBoardWriter {
 public:
  // Creates (truncates) the file and writes the file_version event.
  TensorBoardWriter(const std::string& path, double wall_time);
  // One event at `step` with the scalars (tag, value); flushed.
  void scalars(int64_t step, double wall_time, const std::vector<std::pair<std::string, double>>& values);

  // The framing and encoding, exposed for tests.
  static std::string record(const std::string& data);
  static std::string event(double wall_time, int64_t step, const std::string& file_version,
                           const std::vector<std::pair<std::string, double>>& values);

 private:
  std::ofstream out_;
};

}  // namespace sapps
