// Writes the teacher dataset fuzzer's starting corpus: what write_teacher_dataset writes for an AO
// layout, a stack-0 layout, an empty dataset and a long teacher name.
#include <string>

#include "rl/teacher_dataset.hpp"

using namespace sapps;

static TeacherDataset dataset(int rows, int stack, int obs_dim, int action_dim, const std::string& teacher) {
  TeacherDataset d;
  d.teacher = teacher;
  d.stack = stack, d.obs_dim = obs_dim, d.action_dim = action_dim;
  d.state_dim = stack > 0 ? stack * (obs_dim + action_dim) : obs_dim;
  for (int r = 0; r < rows; ++r) {
    for (int j = 0; j < d.state_dim; ++j) d.states.push_back(0.01f * float(r * 31 + j));
    for (int j = 0; j < action_dim; ++j) d.labels.push_back(-0.1f * float(r + j));
  }
  return d;
}

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string dir = std::string(argv[1]) + "/";
  write_teacher_dataset(dir + "ao.sds", dataset(3, 2, 5, 3, "oracle"));
  write_teacher_dataset(dir + "flat.sds", dataset(4, 0, 6, 2, "shack-hartmann"));
  write_teacher_dataset(dir + "empty.sds", dataset(0, 1, 1, 1, ""));
  write_teacher_dataset(dir + "name.sds", dataset(1, 1, 2, 1, std::string(37, 'b')));
  return 0;
}
