#pragma once
// A deterministic policy a = clip(μ(s)) as plain data, and its file format `.sapps` (version 1,
// docs/policy-format.md): what `sapps export` writes from a checkpoint and deploy/policy.hpp runs
// without LibTorch. No LibTorch here.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace sapps {

// Version 1: plain actors. Version 2 adds LipsNet's Jacobian-normalised combiner (written only for
// LipsNet actors, so a plain actor's file is still version 1). Version 3 adds a weight format per
// layer (float16 weights, written only when a layer has them). Version 4 adds a mean offset (written
// only for an actor with one; it keeps version 3's weight formats). Readers take all four.
inline constexpr uint32_t kPolicyFormatVersion = 4;

// A policy file is missing, truncated, corrupt, of another version or inconsistent.
class PolicyFileError : public FileError {
 public:
  using FileError::FileError;
};

enum class PolicyKind : uint32_t { mlp = 1, ao = 2 };
enum class Activation : uint32_t { none = 0, relu = 1, tanh = 2 };
// Which part of the actor a layer belongs to. mlp: trunk, mean. ao: obs_head, act_head, combiner,
// (LipsNet-L: k_net, k_out), mean.
enum class LayerGroup : uint32_t { trunk = 1, obs_head = 2, act_head = 3, combiner = 4, mean = 5, k_net = 6, k_out = 7 };
// LipsNet (R§3) on an ao actor's combiner f: y = tanh(K·f(x)/(‖∂f/∂x‖_F + eps)).
// global: K a constant (LipsNet-G, softplus already applied); local: K = softplus(k_out(k_net(x)))
// (LipsNet-L), both reading the combiner's input x.
enum class LipsNetKind : uint32_t { none = 0, global = 1, local = 2 };
// How a layer's weight matrix is stored and run. f16: IEEE binary16 in the file and in the runtime
// (half the bytes: the AO actor's 2 MB then fit a 1.25 MB L2), converted to float32 as it is read,
// float32 sums. Biases stay float32.
enum class WeightFormat : uint32_t { f32 = 0, f16 = 1 };
// What is added to μ before the clip. last_action (ao only): the state's newest action frame, the
// action applied last (network.mean_offset = last_action: an integrator).
enum class MeanOffset : uint32_t { none = 0, last_action = 1 };

struct DenseLayer {
  LayerGroup group = LayerGroup::trunk;
  int in = 0, out = 0;
  Activation activation = Activation::none;
  WeightFormat weight_format = WeightFormat::f32;  // f16: every weight is a binary16 value (store_weights_as_f16)
  std::vector<float> weight;  // out × in, row-major (a torch Linear's weight)
  std::vector<float> bias;    // out
};

struct PolicyModel {
  PolicyKind kind = PolicyKind::mlp;
  int obs_dim = 0;        // one observation of the env
  int action_dim = 0;
  int stack = 0;          // ao: frames of observations and of applied actions in the state; mlp: 0
  float max_action = 0;   // μ = max_action·tanh(mean layer) when > 0, else the mean layer itself
  MeanOffset mean_offset = MeanOffset::none;  // then μ += the newest action frame
  LipsNetKind lipsnet = LipsNetKind::none;
  float lipsnet_eps = 0;  // ε of the normalisation
  float lipsnet_k = 0;    // global: K
  std::vector<float> obs_offset, obs_scale;    // obs_dim each: the network reads (obs − offset)·scale
  std::vector<float> action_low, action_high;  // action_dim each: the env's box, the action is clipped to it
  std::vector<DenseLayer> layers;              // groups in the order above, each group's layers in order
  std::string source;                          // free text (where it came from), at most 64 KiB
};

// Checks every rule of the format (sizes, group order and chaining, finite numbers); throws
// PolicyFileError naming `name` and the first violation.
void validate_policy(const PolicyModel& m, const std::string& name);

// Rounds every weight matrix to binary16 (nearest, ties to even) and marks it f16; biases, offsets
// and scales stay float32. Throws PolicyFileError naming the layer if a weight is beyond binary16's
// range (|w| > 65504).
void store_weights_as_f16(PolicyModel& m);

std::string serialise_policy(const PolicyModel& m);
// Parses and validates a whole file's bytes.
PolicyModel parse_policy(const void* data, size_t size, const std::string& name);
PolicyModel read_policy_file(const std::string& path);
// Written atomically (a reader never sees half a file).
void write_policy_file(const std::string& path, const PolicyModel& m);

}  // namespace sapps
