#include "envs/plant/plant_env.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

namespace sapps {

using nlohmann::json;

namespace {

// The reply text as quoted in errors: at most 120 characters.
std::string excerpt(const std::string& line) {
  return "'" + (line.size() > 120 ? line.substr(0, 120) + "..." : line) + "'";
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

const json& field(const json& reply, const char* key, const std::string& what) {
  if (!reply.contains(key)) throw PlantError("reply to " + what + " has no '" + key + "'");
  return reply[key];
}

double number(const json& v, const std::string& name) {
  if (!v.is_number()) throw PlantError(name + " is not a number: " + dump(v));
  return v.get<double>();
}

bool boolean(const json& v, const std::string& name) {
  if (!v.is_boolean()) throw PlantError(name + " is not true/false: " + dump(v));
  return v.get<bool>();
}

// {"shape": [2], "low": [...], "high": [...], "dtype": "float64"}; null bounds are unbounded (not
// for actions: the policy scales its output to a finite box). Every low ≤ its high, at most 1e6 values.
Box parse_box(const json& j, const std::string& name, bool finite_bounds) {
  if (!j.is_object()) throw PlantError(name + " is not an object");
  Box b;
  const json& shape = field(j, "shape", name);
  if (!shape.is_array() || shape.empty()) throw PlantError(name + ".shape is not a non-empty array");
  long long values = 1;
  for (const auto& d : shape) {
    if (!d.is_number_integer() || d.get<long long>() < 1 || d.get<long long>() > 1000000)
      throw PlantError(name + ".shape has a bad entry: " + dump(d));
    b.shape.push_back(d.get<int>());
    values *= d.get<long long>();
    if (values > 1000000) throw PlantError(name + ".shape holds more than 1e6 values: " + dump(shape));
  }
  const double inf = std::numeric_limits<double>::infinity();
  auto bounds = [&](const char* key, double unbounded, std::vector<double>& out) {
    const json& v = field(j, key, name);
    if (!v.is_array() || int(v.size()) != b.size())
      throw PlantError(name + "." + key + " must be an array of " + std::to_string(b.size()) + " values");
    for (size_t i = 0; i < v.size(); ++i)
      out.push_back(v[i].is_null() ? unbounded : number(v[i], name + "." + key + "[" + std::to_string(i) + "]"));
  };
  bounds("low", -inf, b.low);
  bounds("high", inf, b.high);
  for (size_t i = 0; i < b.low.size(); ++i) {
    const std::string at = "[" + std::to_string(i) + "]";
    if (finite_bounds && !(std::isfinite(b.low[i]) && std::isfinite(b.high[i])))
      throw PlantError(name + at + " must have finite low and high: [" + number_text(b.low[i]) + ", " +
                       number_text(b.high[i]) + "]");
    if (!(b.low[i] <= b.high[i]))
      throw PlantError(name + at + ": low " + number_text(b.low[i]) + " is above high " + number_text(b.high[i]));
  }
  if (j.contains("dtype")) {
    if (!j["dtype"].is_string()) throw PlantError(name + ".dtype is not a string");
    b.dtype = j["dtype"].get<std::string>();
  }
  return b;
}

std::vector<double> parse_vector(const json& v, int size, const std::string& name) {
  if (!v.is_array()) throw PlantError(name + " is not an array: " + dump(v));
  if (int(v.size()) != size)
    throw PlantError(name + " has " + std::to_string(v.size()) + " values, expected " + std::to_string(size));
  std::vector<double> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = number(v[i], name + "[" + std::to_string(i) + "]");
  return out;
}

// info: an object of numbers (booleans count as 0/1); absent is empty.
void parse_info(const json& reply, Info& info) {
  info.clear();
  if (!reply.contains("info")) return;
  const json& j = reply["info"];
  if (!j.is_object()) throw PlantError("info is not an object");
  for (const auto& [key, v] : j.items())
    info.set(key, v.is_boolean() ? double(v.get<bool>()) : number(v, "info." + key));
}

}  // namespace

PlantEnv::PlantEnv(PlantLink link, PlantTimeouts timeouts) : link_(std::move(link)), timeouts_(timeouts) {
  const std::string what = "hello";
  try {
    const json reply = request({{"cmd", "hello"}, {"protocol", kPlantProtocolVersion}, {"client", "sapps"}},
                               timeouts_.hello, what);
    const json& version = field(reply, "protocol", what);
    if (!version.is_number_integer() || version.get<long long>() != kPlantProtocolVersion)
      throw PlantError("protocol version mismatch: the plant speaks " + dump(version) + ", sapps speaks " +
                       std::to_string(kPlantProtocolVersion));
    obs_space_ = parse_box(field(reply, "observation_space", what), "observation_space", false);
    action_space_ = parse_box(field(reply, "action_space", what), "action_space", true);
    if (reply.contains("plant") && reply["plant"].is_string()) plant_name_ = reply["plant"].get<std::string>();
    if (reply.contains("rate_hz")) {
      rate_hz_ = number(reply["rate_hz"], "rate_hz");
      if (!(rate_hz_ >= 0) || !std::isfinite(rate_hz_)) throw PlantError("rate_hz must be finite and >= 0: " + dump(reply["rate_hz"]));
    }
    if (reply.contains("max_steps")) {
      // An episode-length hint; anything but a whole number of steps that fits an int is a broken plant.
      const double steps = number(reply["max_steps"], "max_steps");
      if (!(steps >= 0 && steps <= 2147483647.0) || steps != std::floor(steps))
        throw PlantError("max_steps must be a whole number in [0, 2147483647]: " + dump(reply["max_steps"]));
      max_steps_ = int(steps);
    }
  } catch (const PlantError& e) {
    fail(what, e.what());
  }
}

PlantEnv::~PlantEnv() {
  try {
    close();
  } catch (...) {
  }
}

json PlantEnv::request(json message, double timeout_s, const std::string& what) {
  const uint64_t id = ++next_id_;
  message["id"] = id;
  link_.write_line(dump(message), timeout_s);
  const auto start = std::chrono::steady_clock::now();
  while (true) {
    const double left = timeout_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::string line;
    try {
      if (left <= 0) throw PlantError("timeout");
      line = link_.read_line(left);
    } catch (const PlantError&) {
      // Say the request's whole timeout, not what was left of it after skipped stale replies.
      if (link_.up() && std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(timeout_s))
        throw PlantError("no reply within " + seconds_text(timeout_s));
      throw;
    }
    json reply;
    try {
      reply = json::parse(line);
    } catch (const json::exception&) {
      throw PlantError("malformed JSON in the reply: " + excerpt(line));
    }
    if (!reply.is_object()) throw PlantError("the reply is not a JSON object: " + excerpt(line));
    const json& rid = field(reply, "id", what);
    if (!rid.is_number_unsigned()) throw PlantError("reply id is not a non-negative integer: " + excerpt(line));
    if (rid.get<uint64_t>() < id) continue;  // the late answer to a request that timed out
    if (rid.get<uint64_t>() != id)
      throw PlantError("reply id " + dump(rid) + " answers no request (expected " + std::to_string(id) + ")");
    if (!boolean(field(reply, "ok", what), "ok")) {
      const std::string why = reply.contains("error") ? dump(reply["error"]) : "no reason given";
      throw PlantError("the plant refused it: " + why);
    }
    return reply;
  }
}

void PlantEnv::fail(const std::string& what, const std::string& error) {
  std::string note;
  if (link_.up()) {
    try {
      request({{"cmd", "stop"}, {"reason", what + ": " + error}}, timeouts_.stop, "stop");
      note = "safe stop sent and acknowledged";
    } catch (const PlantError& e) {
      note = std::string("safe stop sent, not acknowledged (") + e.what() + ")";
    }
  } else {
    note = "link down, no safe stop sent";
    const std::string status = link_.exit_status(0.5);
    if (!status.empty()) note += "; the plant process " + status;
  }
  failure_ = what + ": " + error + "; " + note;
  throw PlantError("plant " + link_.name() + ": " + failure_);
}

void PlantEnv::check_usable(const std::string& what) const {
  if (!failure_.empty()) throw PlantError("plant " + link_.name() + ": cannot " + what + ", the link failed earlier: " + failure_);
  if (closed_) throw PlantError("plant " + link_.name() + ": cannot " + what + ", the env is closed");
}

void PlantEnv::reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) {
  check_usable("reset");
  const std::string what = "reset";
  std::vector<double> new_obs;
  Info new_info;
  try {
    json message = {{"cmd", "reset"}, {"seed", nullptr}};
    if (seed) message["seed"] = *seed;
    const json reply = request(message, timeouts_.reset, what);
    new_obs = parse_vector(field(reply, "obs", what), obs_space_.size(), "obs");
    parse_info(reply, new_info);
  } catch (const PlantError& e) {
    fail(what, e.what());
  }
  obs = std::move(new_obs);
  info = std::move(new_info);
}

void PlantEnv::step(const std::vector<double>& action, Transition& out) {
  check_action(action, size_t(action_space_.size()));
  check_usable("step");
  const std::string what = "step";
  Transition t;
  try {
    const json reply = request({{"cmd", "step"}, {"action", action}}, timeouts_.step, what);
    t.obs = parse_vector(field(reply, "obs", what), obs_space_.size(), "obs");
    t.reward = number(field(reply, "reward", what), "reward");
    t.terminated = boolean(field(reply, "terminated", what), "terminated");
    t.truncated = boolean(field(reply, "truncated", what), "truncated");
    parse_info(reply, t.info);
  } catch (const PlantError& e) {
    fail(what, e.what());
  }
  out = std::move(t);
}

void PlantEnv::stop(const std::string& reason) {
  check_usable("stop");
  try {
    request({{"cmd", "stop"}, {"reason", reason}}, timeouts_.stop, "stop");
  } catch (const PlantError& e) {
    fail("stop", e.what());
  }
}

void PlantEnv::close() {
  if (closed_) return;
  closed_ = true;
  std::string error;
  if (failure_.empty() && link_.up()) {
    try {
      request({{"cmd", "close"}}, timeouts_.close, "close");
    } catch (const PlantError& e) {
      error = e.what();
    }
  }
  link_.close(2.0);
  if (!error.empty()) throw PlantError("plant " + link_.name() + ": close: " + error);
}

}  // namespace sapps
