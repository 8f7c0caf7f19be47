#pragma once
// Small LibTorch helpers shared by the algorithms (rl/ppo.cpp, rl/offpolicy_common.cpp): the thread
// set-up, tensors from buffers, and bytes in and out of checkpoint archives. Included by rl/*.cpp only.
#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <torch/torch.h>

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/zip_verify.hpp"

namespace sapps {

// Threads of the matrix products. Debian's libtorch calls BLAS through libblas.so.3: with OpenBLAS
// behind it (libopenblas0-pthread, installed by scripts/install-deps.sh; the reference BLAS is ~20x
// slower) its thread count is set here. Torch's own intra-op pool stays at one thread: with two, its
// spinning OpenMP workers took the second core from OpenBLAS's (a SAPPS gradient step 18.1 ms with
// two BLAS threads, 23.0 ms with two torch threads, 21.4 ms with one of each; bench_learner).
inline void use_blas_threads(int n) {
  static int current = 0;
  static auto* openblas = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (current == 0) {
    at::set_num_threads(1);
    try {
      at::set_num_interop_threads(1);
    } catch (const c10::Error&) {
      // Already set in this process (it can be set only once).
    }
  }
  if (n == current) return;
  if (openblas) openblas(n);
  current = n;
}

// Every checkpoint is read through here: its CRC-32s are checked first (LibTorch does not check
// them), so a corrupted file is refused by name instead of loading changed weights.
inline void load_verified_archive(torch::serialize::InputArchive& in, const std::string& path) {
  verify_zip_file(path);
  try {
    in.load_from(path);
  } catch (const c10::Error& e) {
    throw FileError(path + ": not a sapps checkpoint: " + std::string(e.what_without_backtrace()));
  }
}

inline torch::Tensor bytes_tensor(const std::string& s) {
  torch::Tensor t = torch::empty({int64_t(s.size())}, torch::kUInt8);
  std::copy(s.begin(), s.end(), t.data_ptr<uint8_t>());
  return t;
}

inline std::string read_bytes(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return std::string(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()), size_t(c.numel()));
}

// A rows × cols float32 tensor of its own, copied from a row-major buffer (float32, or float64 converted).
inline torch::Tensor float_tensor(const std::vector<float>& v, int64_t rows, int64_t cols) {
  return torch::from_blob(const_cast<float*>(v.data()), {rows, cols}, torch::kFloat32).clone();
}
inline torch::Tensor float_tensor(const std::vector<double>& v, int64_t rows, int64_t cols) {
  return torch::from_blob(const_cast<double*>(v.data()), {rows, cols}, torch::kFloat64).to(torch::kFloat32);
}

// Ends a checkpoint every algorithm writes: the run's configuration and state/action sizes, then the
// archive written atomically to `path` (a crash leaves the previous checkpoint whole).
inline void finish_checkpoint(torch::serialize::OutputArchive& out, const std::string& path, const std::string& config_toml,
                              int64_t state_dim, int64_t action_dim) {
  out.write("config", bytes_tensor(config_toml));
  out.write("layout", torch::tensor({state_dim, action_dim}, torch::kInt64));
  std::ostringstream os;
  out.save_to(os);
  write_file_atomically(path, os.str());
}

}  // namespace sapps
