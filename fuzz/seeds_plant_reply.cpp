// Writes the plant reply fuzzer's starting corpus: whole sessions as docs/plant-protocol.md's
// examples and tools/plant_bridge.py answer (hello, reset, steps, stop, close), an episode that
// ends, a late reply to skip, a refusal, and a few replies with their fields of other types.
#include <fstream>
#include <string>

static void seed(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string dir = std::string(argv[1]) + "/";
  const std::string hello =
      "{\"id\": 1, \"ok\": true, \"protocol\": 1, \"plant\": \"sim-hover\", "
      "\"observation_space\": {\"shape\": [2], \"low\": [null, -0.2], \"high\": [null, 0.2], \"dtype\": \"float64\"}, "
      "\"action_space\": {\"shape\": [1], \"low\": [-0.2], \"high\": [0.2], \"dtype\": \"float64\"}, "
      "\"rate_hz\": 10.0, \"max_steps\": 100}\n";
  const std::string reset = "{\"id\": 2, \"ok\": true, \"obs\": [0.1036, 0.0], \"info\": {\"height\": 0.1036}}\n";
  auto step = [](int id, bool end) {
    return "{\"id\": " + std::to_string(id) +
           ", \"ok\": true, \"obs\": [0.1158, 0.12], \"reward\": -0.8842, \"terminated\": " + (end ? "true" : "false") +
           ", \"truncated\": false, \"info\": {\"height\": 0.1158, \"velocity\": 0.12, \"flying\": true}}\n";
  };
  auto ok = [](int id) { return "{\"id\": " + std::to_string(id) + ", \"ok\": true}\n"; };
  std::string session = hello + reset;
  for (int id = 3; id < 11; ++id) session += step(id, false);
  seed(dir + "session", session + ok(11) + ok(12));
  seed(dir + "episode_ends", hello + reset + step(3, false) + step(4, true) + ok(5) + ok(6));
  seed(dir + "late_reply", hello + reset + "{\"id\": 1, \"ok\": true}\n" + step(3, false) + ok(4));
  seed(dir + "refused", hello + "{\"id\": 2, \"ok\": false, \"error\": \"not flying: reset first\"}\n" + ok(3));
  seed(dir + "odd_fields",
       "{\"id\": 1, \"ok\": true, \"protocol\": 1, \"observation_space\": {\"shape\": [2, 1], \"low\": [-1e308, null], "
       "\"high\": [1, 2]}, \"action_space\": {\"shape\": [3], \"low\": [0, 0, 0], \"high\": [1, 1, 1], \"dtype\": \"float32\"}, "
       "\"max_steps\": 7}\n" + reset + "{\"id\": 3, \"ok\": true, \"obs\": [1, 2], \"reward\": 0, \"terminated\": 0}\n" + ok(4));
  seed(dir + "version", "{\"id\": 1, \"ok\": true, \"protocol\": 2}\n" + ok(2));
  // A step limit beyond int (plant_env.cpp converted it to int unchecked: undefined behaviour).
  const std::string limit = "\"max_steps\": 100";
  std::string big = hello;
  big.replace(big.find(limit), limit.size(), "\"max_steps\": 1e10");
  seed(dir + "max_steps_beyond_int", big + reset + ok(3) + ok(4));
  return 0;
}
