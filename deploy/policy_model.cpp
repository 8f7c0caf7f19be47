#include "deploy/policy_model.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "core/atomic_file.hpp"
#include "core/crc32c.hpp"
#include "core/float16.hpp"

namespace sapps {

namespace {

constexpr char kMagic[8] = {'S', 'A', 'P', 'P', 'S', 'P', 'O', 'L'};
constexpr uint32_t kHeaderBytes = 64;
constexpr int kMaxDim = 1 << 16;          // any one size
constexpr int kMaxLayers = 64;
constexpr uint32_t kMaxSource = 1 << 16;  // bytes of source text
constexpr int kMaxStack = 64;

[[noreturn]] void bad(const std::string& name, const std::string& what) {
  throw PolicyFileError(name + ": " + what);
}

const char* group_name(LayerGroup g) {
  switch (g) {
    case LayerGroup::trunk: return "trunk";
    case LayerGroup::obs_head: return "obs_head";
    case LayerGroup::act_head: return "act_head";
    case LayerGroup::combiner: return "combiner";
    case LayerGroup::mean: return "mean";
    case LayerGroup::k_net: return "k_net";
    case LayerGroup::k_out: return "k_out";
  }
  return "?";
}

bool is_float16_value(float w) { return std::isfinite(w) && round_to_float16(double(w)) == double(w); }

bool all_finite(const std::vector<float>& v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// Little-endian writer and bounds-checked reader (x86 and ARM are both little-endian; the format is).
struct Writer {
  std::string bytes;
  void u32(uint32_t v) { raw(&v, 4); }
  void u64(uint64_t v) { raw(&v, 8); }
  void f32(float v) { raw(&v, 4); }
  void floats(const std::vector<float>& v) { raw(v.data(), v.size() * 4); }
  void halves(const std::vector<float>& v) {
    for (float x : v) {
      const uint16_t h = float16_bits(double(x));
      raw(&h, 2);
    }
  }
  void align4() {
    while (bytes.size() % 4) bytes.push_back('\0');
  }
  void raw(const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); }
};

struct Reader {
  const unsigned char* p;
  size_t size, at = 0;
  const std::string& name;
  void need(size_t n, const char* what) {
    if (n > size - at) bad(name, std::string("truncated: the file ends inside ") + what);
  }
  uint32_t u32(const char* what) {
    need(4, what);
    uint32_t v;
    std::memcpy(&v, p + at, 4);
    at += 4;
    return v;
  }
  uint64_t u64(const char* what) {
    need(8, what);
    uint64_t v;
    std::memcpy(&v, p + at, 8);
    at += 8;
    return v;
  }
  float f32(const char* what) {
    const uint32_t b = u32(what);
    float v;
    std::memcpy(&v, &b, 4);
    return v;
  }
  std::vector<float> floats(size_t n, const char* what) {
    need(n * 4, what);
    std::vector<float> v(n);
    std::memcpy(v.data(), p + at, n * 4);
    at += n * 4;
    return v;
  }
  std::vector<float> halves(size_t n, const char* what) {
    need(n * 2, what);
    std::vector<float> v(n);
    for (size_t i = 0; i < n; ++i) {
      uint16_t h;
      std::memcpy(&h, p + at + 2 * i, 2);
      v[i] = float(float16_value(h));  // NaN and infinity come through, for validate_policy to refuse
    }
    at += n * 2;
    return v;
  }
  void align4(const char* what) {
    const size_t pad = (4 - at % 4) % 4;
    need(pad, what);
    at += pad;
  }
};

int checked_dim(uint32_t v, const std::string& name, const char* what, int lo = 1) {
  if (v < uint32_t(lo) || v > uint32_t(kMaxDim))
    bad(name, std::string(what) + " = " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                  std::to_string(kMaxDim) + "]");
  return int(v);
}

}  // namespace

void validate_policy(const PolicyModel& m, const std::string& name) {
  const bool ao = m.kind == PolicyKind::ao;
  if (m.kind != PolicyKind::mlp && !ao) bad(name, "unknown policy kind " + std::to_string(uint32_t(m.kind)));
  if (m.obs_dim < 1 || m.obs_dim > kMaxDim) bad(name, "obs_dim = " + std::to_string(m.obs_dim) + " is out of range");
  if (m.action_dim < 1 || m.action_dim > kMaxDim) bad(name, "action_dim = " + std::to_string(m.action_dim) + " is out of range");
  if (ao ? (m.stack < 1 || m.stack > kMaxStack) : m.stack != 0)
    bad(name, "stack = " + std::to_string(m.stack) + (ao ? " must be in [1, 64] for an ao policy" : " must be 0 for an mlp policy"));
  if (!std::isfinite(m.max_action) || m.max_action < 0) bad(name, "max_action must be finite and >= 0");
  const auto sized = [&](const std::vector<float>& v, int n, const char* what) {
    if (int(v.size()) != n) bad(name, std::string(what) + " has " + std::to_string(v.size()) + " values, expected " + std::to_string(n));
    if (!all_finite(v)) bad(name, std::string(what) + " holds a NaN or infinity");
  };
  sized(m.obs_offset, m.obs_dim, "obs_offset");
  sized(m.obs_scale, m.obs_dim, "obs_scale");
  sized(m.action_low, m.action_dim, "action_low");
  sized(m.action_high, m.action_dim, "action_high");
  for (int j = 0; j < m.action_dim; ++j)
    if (!(m.action_low[j] <= m.action_high[j])) bad(name, "action_low[" + std::to_string(j) + "] > action_high");
  if (m.source.size() > kMaxSource) bad(name, "source text over 64 KiB");
  if (m.layers.empty() || int(m.layers.size()) > kMaxLayers)
    bad(name, std::to_string(m.layers.size()) + " layers (1 to " + std::to_string(kMaxLayers) + " allowed)");

  // Groups in order, each non-empty, the mean layer last; every layer's input is the previous one's output.
  const bool lips = m.lipsnet != LipsNetKind::none, local = m.lipsnet == LipsNetKind::local;
  if (m.lipsnet != LipsNetKind::none && m.lipsnet != LipsNetKind::global && !local)
    bad(name, "unknown LipsNet kind " + std::to_string(uint32_t(m.lipsnet)));
  if (lips && !ao) bad(name, "LipsNet needs an ao policy (it wraps the combiner)");
  if (m.mean_offset != MeanOffset::none && m.mean_offset != MeanOffset::last_action)
    bad(name, "unknown mean offset " + std::to_string(uint32_t(m.mean_offset)));
  if (m.mean_offset == MeanOffset::last_action && !ao) bad(name, "a last-action mean offset needs an ao policy (its state holds the applied actions)");
  if (lips && !(std::isfinite(m.lipsnet_eps) && m.lipsnet_eps > 0)) bad(name, "lipsnet eps must be finite and > 0");
  if (m.lipsnet == LipsNetKind::global && !(std::isfinite(m.lipsnet_k) && m.lipsnet_k > 0))
    bad(name, "lipsnet K must be finite and > 0");
  std::vector<LayerGroup> order = ao ? std::vector<LayerGroup>{LayerGroup::obs_head, LayerGroup::act_head, LayerGroup::combiner}
                                     : std::vector<LayerGroup>{LayerGroup::trunk};
  if (local) order.push_back(LayerGroup::k_net), order.push_back(LayerGroup::k_out);
  order.push_back(LayerGroup::mean);
  size_t previous = 0;
  int obs_head_out = 0, act_head_out = 0, prev_out = 0, features = 0;
  for (size_t i = 0; i < m.layers.size(); ++i) {
    const DenseLayer& l = m.layers[i];
    const std::string at = "layer " + std::to_string(i) + " (" + group_name(l.group) + ")";
    size_t p = 0;
    while (p < order.size() && order[p] != l.group) ++p;
    if (p == order.size()) bad(name, at + ": not a group of " + std::string(ao ? "an ao" : "an mlp") + " policy");
    if ((i == 0 && p != 0) || (i > 0 && (p < previous || p > previous + 1)))
      bad(name, at + ": group " + group_name(order[i == 0 ? 0 : std::min(previous + 1, order.size() - 1)]) +
                    " is missing or the groups are out of order");
    const bool first_of_group = i == 0 || p != previous;
    previous = p;
    if (l.in < 1 || l.in > kMaxDim || l.out < 1 || l.out > kMaxDim) bad(name, at + ": sizes out of range");
    int want_in = prev_out;
    if (first_of_group) {
      switch (l.group) {
        case LayerGroup::trunk: want_in = m.obs_dim; break;
        case LayerGroup::obs_head: want_in = m.stack * m.obs_dim; break;
        case LayerGroup::act_head: want_in = m.stack * m.action_dim; break;
        case LayerGroup::combiner: want_in = obs_head_out + act_head_out; break;
        case LayerGroup::k_net: want_in = obs_head_out + act_head_out; break;
        case LayerGroup::k_out: want_in = prev_out; break;
        case LayerGroup::mean: want_in = features; break;
      }
    }
    if (l.in != want_in)
      bad(name, at + ": reads " + std::to_string(l.in) + " values where " + std::to_string(want_in) + " come in");
    if (l.group == LayerGroup::mean) {
      if (l.out != m.action_dim) bad(name, at + ": gives " + std::to_string(l.out) + " values, action_dim is " + std::to_string(m.action_dim));
      if (l.activation != Activation::none) bad(name, at + ": the mean layer has no activation");
      if (i + 1 != m.layers.size()) bad(name, at + ": the mean layer must be the last");
    } else if (l.group == LayerGroup::k_out) {
      if (l.out != 1 || l.activation != Activation::none) bad(name, at + ": k_out gives one value, no activation");
      if (!(i + 1 < m.layers.size() && m.layers[i + 1].group == LayerGroup::mean)) bad(name, at + ": k_out is one layer");
    } else if (l.activation != Activation::relu && l.activation != Activation::tanh) {
      bad(name, at + ": activation must be relu or tanh");
    }
    if (lips && l.group == LayerGroup::combiner && l.activation != Activation::relu)
      bad(name, at + ": a LipsNet combiner is a ReLU network (its Jacobian is computed in closed form)");
    if (l.weight.size() != size_t(l.in) * size_t(l.out) || l.bias.size() != size_t(l.out)) bad(name, at + ": weight or bias size");
    if (!all_finite(l.weight) || !all_finite(l.bias)) bad(name, at + ": a weight or bias is NaN or infinite");
    if (l.weight_format != WeightFormat::f32 && l.weight_format != WeightFormat::f16)
      bad(name, at + ": unknown weight format " + std::to_string(uint32_t(l.weight_format)));
    if (l.weight_format == WeightFormat::f16)
      for (size_t k = 0; k < l.weight.size(); ++k)
        if (!is_float16_value(l.weight[k])) bad(name, at + ": weight " + std::to_string(k) + " of a float16 layer is not a float16 value");
    const bool last_of_group = i + 1 == m.layers.size() || m.layers[i + 1].group != l.group;
    if (last_of_group && l.group == LayerGroup::obs_head) obs_head_out = l.out;
    if (last_of_group && l.group == LayerGroup::act_head) act_head_out = l.out;
    prev_out = l.out;  // the heads are parallel: the act head's first layer reads the state (above)
    if (last_of_group && (l.group == LayerGroup::combiner || l.group == LayerGroup::trunk)) features = l.out;
  }
  if (m.layers.back().group != LayerGroup::mean) bad(name, "the last layer must be the mean layer");
}

std::string serialise_policy(const PolicyModel& m) {
  validate_policy(m, "serialise_policy");
  bool any_f16 = false;
  for (const DenseLayer& l : m.layers) any_f16 = any_f16 || l.weight_format == WeightFormat::f16;
  const uint32_t version = m.mean_offset != MeanOffset::none ? 4  // the lowest that holds it
                           : any_f16                           ? 3
                           : m.lipsnet == LipsNetKind::none    ? 1
                                                               : 2;
  Writer w;
  w.raw(kMagic, 8);
  w.u32(version);
  w.u32(kHeaderBytes);
  w.u64(0);  // file_bytes, filled in below
  w.u32(uint32_t(m.kind));
  w.u32(uint32_t(m.obs_dim));
  w.u32(uint32_t(m.action_dim));
  w.u32(uint32_t(m.stack));
  w.u32(uint32_t(m.layers.size()));
  w.f32(m.max_action);
  w.u32(uint32_t(m.source.size()));
  w.u32(uint32_t(m.lipsnet));  // version 1: the three reserved words are zero
  w.f32(m.lipsnet == LipsNetKind::none ? 0.0f : m.lipsnet_eps);
  w.f32(m.lipsnet == LipsNetKind::global ? m.lipsnet_k : 0.0f);
  if (version >= 4) w.u32(uint32_t(m.mean_offset));
  w.floats(m.obs_offset);
  w.floats(m.obs_scale);
  w.floats(m.action_low);
  w.floats(m.action_high);
  for (const DenseLayer& l : m.layers) {
    w.u32(uint32_t(l.group));
    w.u32(uint32_t(l.in));
    w.u32(uint32_t(l.out));
    w.u32(uint32_t(l.activation));
    if (version >= 3) w.u32(uint32_t(l.weight_format));
  }
  w.raw(m.source.data(), m.source.size());
  w.align4();
  for (const DenseLayer& l : m.layers) {
    if (l.weight_format == WeightFormat::f16) {
      w.halves(l.weight);
      w.align4();
    } else {
      w.floats(l.weight);
    }
    w.floats(l.bias);
  }
  const uint64_t total = w.bytes.size() + 4;
  std::memcpy(&w.bytes[16], &total, 8);
  w.u32(crc32c(w.bytes.data(), w.bytes.size()));
  return w.bytes;
}

PolicyModel parse_policy(const void* data, size_t size, const std::string& name) {
  Reader r{static_cast<const unsigned char*>(data), size, 0, name};
  if (size < kHeaderBytes + 4) bad(name, "truncated: " + std::to_string(size) + " bytes, not even a header");
  if (std::memcmp(r.p, kMagic, 8) != 0) bad(name, "not a sapps policy file (no SAPPSPOL magic)");
  r.at = 8;
  const uint32_t version = r.u32("the header");
  if (version < 1 || version > kPolicyFormatVersion)
    bad(name, "format version " + std::to_string(version) + "; this sapps reads versions 1 to " + std::to_string(kPolicyFormatVersion));
  if (r.u32("the header") != kHeaderBytes) bad(name, "header size is not 64 bytes");
  const uint64_t file_bytes = r.u64("the header");
  if (file_bytes > size) bad(name, "truncated: " + std::to_string(size) + " of " + std::to_string(file_bytes) + " bytes");
  if (file_bytes < size) bad(name, std::to_string(size - file_bytes) + " bytes after the end of the policy");
  uint32_t stored_crc;
  std::memcpy(&stored_crc, r.p + size - 4, 4);
  const bool crc_ok = crc32c(r.p, size - 4) == stored_crc;
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION  // the fuzzer's mutations must get past it
  if (!crc_ok) bad(name, "checksum mismatch: the file is corrupt");
#else
  (void)crc_ok;
#endif
  r.size = size - 4;  // the trailer is not content

  PolicyModel m;
  m.kind = PolicyKind(r.u32("the header"));
  m.obs_dim = checked_dim(r.u32("the header"), name, "obs_dim");
  m.action_dim = checked_dim(r.u32("the header"), name, "action_dim");
  m.stack = checked_dim(r.u32("the header"), name, "stack", 0);
  const uint32_t layers = r.u32("the header");
  if (layers < 1 || layers > uint32_t(kMaxLayers)) bad(name, std::to_string(layers) + " layers (1 to 64 allowed)");
  m.max_action = r.f32("the header");
  const uint32_t source_bytes = r.u32("the header");
  if (source_bytes > kMaxSource) bad(name, "source text over 64 KiB");
  m.lipsnet = LipsNetKind(r.u32("the header"));
  m.lipsnet_eps = r.f32("the header");
  m.lipsnet_k = r.f32("the header");
  if (version == 1 && (m.lipsnet != LipsNetKind::none || m.lipsnet_eps != 0 || m.lipsnet_k != 0))
    bad(name, "version 1 with nonzero reserved header words");
  if (version == 2 && m.lipsnet == LipsNetKind::none) bad(name, "version 2 without a LipsNet block");
  r.at = kHeaderBytes;
  if (version >= 4) {
    m.mean_offset = MeanOffset(r.u32("the mean offset"));
    if (m.mean_offset == MeanOffset::none) bad(name, "version 4 without a mean offset");
  }
  m.obs_offset = r.floats(size_t(m.obs_dim), "obs_offset");
  m.obs_scale = r.floats(size_t(m.obs_dim), "obs_scale");
  m.action_low = r.floats(size_t(m.action_dim), "action_low");
  m.action_high = r.floats(size_t(m.action_dim), "action_high");
  m.layers.resize(layers);
  for (DenseLayer& l : m.layers) {
    l.group = LayerGroup(r.u32("the layer table"));
    l.in = checked_dim(r.u32("the layer table"), name, "a layer's input size");
    l.out = checked_dim(r.u32("the layer table"), name, "a layer's output size");
    l.activation = Activation(r.u32("the layer table"));
    if (version >= 3) l.weight_format = WeightFormat(r.u32("the layer table"));
  }
  r.need(source_bytes, "the source text");
  m.source.assign(reinterpret_cast<const char*>(r.p + r.at), source_bytes);
  r.at += source_bytes;
  while (r.at % 4) ++r.at;
  bool any_f16 = false;
  for (size_t i = 0; i < m.layers.size(); ++i) {
    DenseLayer& l = m.layers[i];
    const size_t n = size_t(l.in) * size_t(l.out);
    if (l.weight_format == WeightFormat::f16) {
      l.weight = r.halves(n, "the weights");
      r.align4("the weights");
      any_f16 = true;
    } else if (l.weight_format == WeightFormat::f32) {
      l.weight = r.floats(n, "the weights");
    } else {
      bad(name, "layer " + std::to_string(i) + ": unknown weight format " + std::to_string(uint32_t(l.weight_format)));
    }
    l.bias = r.floats(size_t(l.out), "the weights");
  }
  if (version == 3 && !any_f16) bad(name, "version 3 without a float16 layer");
  if (r.at != r.size) bad(name, std::to_string(r.size - r.at) + " unexplained bytes before the checksum");
  validate_policy(m, name);
  return m;
}

PolicyModel read_policy_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw PolicyFileError(path + ": is a folder, not a policy file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PolicyFileError(path + ": cannot open the policy file");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_policy(bytes.data(), bytes.size(), path);
}

void store_weights_as_f16(PolicyModel& m) {
  for (size_t i = 0; i < m.layers.size(); ++i) {
    DenseLayer& l = m.layers[i];
    for (size_t k = 0; k < l.weight.size(); ++k) {
      const double h = round_to_float16(double(l.weight[k]));
      if (!std::isfinite(h))
        bad("store_weights_as_f16", "layer " + std::to_string(i) + " weight " + std::to_string(k) + " = " +
                                        std::to_string(l.weight[k]) + " is beyond float16's range (65504)");
      l.weight[k] = float(h);
    }
    l.weight_format = WeightFormat::f16;
  }
}

void write_policy_file(const std::string& path, const PolicyModel& m) { write_file_atomically(path, serialise_policy(m)); }

}  // namespace sapps
