#pragma once
// The Gymnasium-style interface every sapps environment implements: spaces, reset(seed) and
// step(action) -> (obs, reward, terminated, truncated, info).
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sapps {

// A box space: shape, element-wise bounds, and the dtype the observation is quantised to.
struct Box {
  std::vector<int> shape;
  std::vector<double> low, high;
  std::string dtype = "float64";  // float16 | float32 | float64

  static Box uniform(std::vector<int> shape, double low, double high, std::string dtype = "float64");
  int size() const;
  bool contains(const std::vector<double>& x) const;
};

// Named scalar diagnostics of a step (coupling, tilt_error, strehl, ...). Reused between steps
// without reallocating once its keys exist.
class Info {
 public:
  void set(const std::string& key, double value);
  bool has(const std::string& key) const;
  double get(const std::string& key) const;  // throws if absent
  const std::vector<std::pair<std::string, double>>& items() const { return items_; }
  void clear() { items_.clear(); }

 private:
  std::vector<std::pair<std::string, double>> items_;
};

struct Transition {
  std::vector<double> obs;
  double reward = 0;
  bool terminated = false;
  bool truncated = false;
  Info info;
};

class Env {
 public:
  virtual ~Env() = default;
  virtual const Box& observation_space() const = 0;
  virtual const Box& action_space() const = 0;
  // Starts an episode. With a seed, the env's random streams restart from it (reproducible).
  virtual void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) = 0;
  // Validates the action (size, finite values) and advances one step.
  virtual void step(const std::vector<double>& action, Transition& out) = 0;
};

// Throws InputError naming the index and value of the first NaN/Inf entry, or the size mismatch.
void check_action(const std::vector<double>& action, size_t expected_size);

}  // namespace sapps
