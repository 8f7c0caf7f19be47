#pragma once
// The reference's observation-and-action stacking wrapper (A§11): keeps the last `stack`
// observations and the actions that produced them, oldest first, newest last. At reset both stacks
// are zeroed and the last row gets the reset observation with a zero action. The observation it
// returns is [obs stack (stack x obs_dim) flattened, action stack (stack x act_dim) flattened].
#include <deque>
#include <memory>

#include "envs/env.hpp"

namespace sapps {

class FrameStack : public Env {
 public:
  FrameStack(std::unique_ptr<Env> env, int stack);
  const Box& observation_space() const override { return obs_space_; }
  const Box& action_space() const override { return inner_->action_space(); }
  void reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) override;
  void step(const std::vector<double>& action, Transition& out) override;
  Env& inner() { return *inner_; }
  int stack() const { return stack_; }
  void current_state(std::vector<double>& out) const { assemble(out); }  // what the last reset or step returned

 private:
  void assemble(std::vector<double>& out) const;
  std::unique_ptr<Env> inner_;
  int stack_, obs_dim_, act_dim_;
  Box obs_space_;
  std::deque<std::vector<double>> obs_rows_, act_rows_;
};

}  // namespace sapps
