#include "envs/env.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace sapps {

Box Box::uniform(std::vector<int> shape, double low, double high, std::string dtype) {
  Box b;
  b.shape = std::move(shape);
  const int n = b.size();
  b.low.assign(n, low);
  b.high.assign(n, high);
  b.dtype = std::move(dtype);
  return b;
}

int Box::size() const {
  int n = 1;
  for (int d : shape) n *= d;
  return n;
}

bool Box::contains(const std::vector<double>& x) const {
  if (int(x.size()) != size()) return false;
  for (size_t i = 0; i < x.size(); ++i)
    if (!(x[i] >= low[i] && x[i] <= high[i])) return false;
  return true;
}

void Info::set(const std::string& key, double value) {
  for (auto& kv : items_)
    if (kv.first == key) {
      kv.second = value;
      return;
    }
  items_.emplace_back(key, value);
}

bool Info::has(const std::string& key) const {
  for (const auto& kv : items_)
    if (kv.first == key) return true;
  return false;
}

double Info::get(const std::string& key) const {
  for (const auto& kv : items_)
    if (kv.first == key) return kv.second;
  throw InputError("info has no entry '" + key + "'");
}

void check_action(const std::vector<double>& action, size_t expected_size) {
  if (action.size() != expected_size)
    throw InputError("action has " + std::to_string(action.size()) + " values, expected " + std::to_string(expected_size));
  for (size_t i = 0; i < action.size(); ++i)
    if (!std::isfinite(action[i])) {
      std::ostringstream msg;
      msg << "action[" << i << "] = " << action[i] << " is not finite";
      throw InputError(msg.str());
    }
}

}  // namespace sapps
