#pragma once
// An Env whose dynamics live outside sapps: a real quadcopter (or any plant) behind the plant
// protocol of docs/plant-protocol.md, over a PlantLink. The constructor does the handshake and
// takes the spaces the plant announces.
//
// On any failure (timeout, EOF, write error, malformed or unexpected reply, wrong sizes, version
// mismatch, a refused command) the env sends the safe-stop command if the link is still up, waits
// up to timeouts.stop for its acknowledgement, and throws PlantError saying what went wrong and
// whether the stop was acknowledged. The caller's Transition / obs / info are left as they were.
// After a failure every call throws PlantError naming the first failure.
// A bad action (NaN, wrong size) throws InputError before anything is sent; the env stays usable.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "envs/env.hpp"
#include "envs/plant/plant_link.hpp"

namespace sapps {

inline constexpr int kPlantProtocolVersion = 1;

// Seconds to wait for each reply. A reply longer than this is a failure.
struct PlantTimeouts {
  double hello = 10.0;  // handshake (the plant may be opening its radio link)
  double reset = 30.0;  // a reset on hardware takes off (≈ 4 s in the thesis's set-up)
  double step = 1.0;    // a 10 Hz plant answers a step after ≈ 0.1 s
  double stop = 10.0;   // the stop's acknowledgement comes after landing (≈ 3 s)
  double close = 10.0;
};

class PlantEnv : public Env {
 public:
  explicit PlantEnv(PlantLink link, PlantTimeouts timeouts = {});
  ~PlantEnv() override;  // close(), errors swallowed

  const Box& observation_space() const override { return obs_space_; }
  const Box& action_space() const override { return action_space_; }
  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) override;
  void step(const std::vector<double>& action, Transition& out) override;

  // Safe stop (land, motors off): the plant acknowledges once it is safe. A later reset flies again.
  void stop(const std::string& reason);
  // Ends the session: the plant stops safely and hangs up; the link is closed. Idempotent.
  void close();

  // What the plant announced in the handshake.
  const std::string& plant_name() const { return plant_name_; }
  double rate_hz() const { return rate_hz_; }
  int max_steps() const { return max_steps_; }
  bool failed() const { return !failure_.empty(); }
  PlantLink& link() { return link_; }

 private:
  // One request and its reply (matched by id; stale replies to timed-out requests are skipped).
  // Throws PlantError without stopping; the public calls wrap it with fail().
  nlohmann::json request(nlohmann::json message, double timeout_s, const std::string& what);
  [[noreturn]] void fail(const std::string& what, const std::string& error);
  void check_usable(const std::string& what) const;

  PlantLink link_;
  PlantTimeouts timeouts_;
  Box obs_space_, action_space_;
  std::string plant_name_;
  double rate_hz_ = 0;
  int max_steps_ = 0;
  uint64_t next_id_ = 0;
  std::string failure_;
  bool closed_ = false;
};

}  // namespace sapps
