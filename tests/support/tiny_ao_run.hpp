#pragma once
// The `sapps train` arguments of a tiny AO run of the thesis env (4 envs, H = 16, epochs of 80 steps,
// a checkpoint each epoch): seconds, not hours. Tests add the length and seed they need.
#include <string>

namespace sapps::test {

inline const std::string kTinyAoRun =
    " --config ao/v50/sapps --set train.envs=4 --set ppo.steps_per_collect=40 --set train.steps_per_epoch=80"
    " --set ppo.batch_size=20 --set ppo.repeat_per_collect=2 --set network.hidden=16 --set eval.episodes=2"
    " --set train.checkpoint_every_epochs=1 --set ppo.lr=1e-3";

}  // namespace sapps::test
