#pragma once
// A recorded teacher dataset: states the student sees and the teacher's action for each, so that a
// student can be cloned from data recorded elsewhere (a bench's wavefront-sensor loop, another run).
// File format (docs/teacher-dataset.md), little-endian:
//   0  "SAPPSTDS"         8 bytes
//   8  u32 version (1)    12 u32 header bytes (64)   16 u64 file bytes (with the trailer)
//   24 u64 rows           32 u32 state_dim           36 u32 action_dim
//   40 u32 stack          44 u32 obs_dim (frames of obs_dim observations then of action_dim actions;
//                            stack 0: the state is obs_dim observations)
//   48 u32 teacher name bytes   52..63 zero
//   64 teacher name (UTF-8), zero-padded to a multiple of 4
//   then rows × (state_dim + action_dim) float32: each row its state, then its label
//   last 4 bytes: CRC-32C of everything before them
// Every defect on reading is a MalformedFileError (core/error.hpp) naming the file and the byte where it is.
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace sapps {

struct TeacherDataset {
  std::string teacher;   // who labelled it ("oracle", "shack-hartmann", a bench's name)
  int state_dim = 0, action_dim = 0;
  int stack = 0, obs_dim = 0;  // the state's layout (rl/networks.hpp StateLayout)
  std::vector<float> states, labels;  // rows × state_dim and rows × action_dim, row-major
  int64_t rows() const { return action_dim > 0 ? int64_t(labels.size()) / action_dim : 0; }
};

std::string encode_teacher_dataset(const TeacherDataset& d);
// Checks everything (magic, version, sizes, checksum, layout, finite values) before returning.
TeacherDataset decode_teacher_dataset(const std::string& bytes, const std::string& path);

void write_teacher_dataset(const std::string& path, const TeacherDataset& d);  // atomically
TeacherDataset read_teacher_dataset(const std::string& path);

}  // namespace sapps
