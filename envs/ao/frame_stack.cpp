#include "envs/ao/frame_stack.hpp"

#include <algorithm>

#include "core/error.hpp"

namespace sapps {

FrameStack::FrameStack(std::unique_ptr<Env> env, int stack) : inner_(std::move(env)), stack_(stack) {
  if (stack < 1) throw InputError("frame stack: stack must be >= 1, got " + std::to_string(stack));
  const Box& o = inner_->observation_space();
  const Box& a = inner_->action_space();
  obs_dim_ = o.size();
  act_dim_ = a.size();
  obs_space_.shape = {stack_ * (obs_dim_ + act_dim_)};
  for (int s = 0; s < stack_; ++s) {
    obs_space_.low.insert(obs_space_.low.end(), o.low.begin(), o.low.end());
    obs_space_.high.insert(obs_space_.high.end(), o.high.begin(), o.high.end());
  }
  for (int s = 0; s < stack_; ++s) {
    obs_space_.low.insert(obs_space_.low.end(), a.low.begin(), a.low.end());
    obs_space_.high.insert(obs_space_.high.end(), a.high.begin(), a.high.end());
  }
  obs_space_.dtype = "float64";
}

void FrameStack::assemble(std::vector<double>& out) const {
  out.clear();
  for (const auto& r : obs_rows_) out.insert(out.end(), r.begin(), r.end());
  for (const auto& r : act_rows_) out.insert(out.end(), r.begin(), r.end());
}

void FrameStack::reset(std::optional<uint64_t> seed, std::vector<double>& obs, Info& info) {
  std::vector<double> first;
  inner_->reset(seed, first, info);
  obs_rows_.assign(stack_, std::vector<double>(obs_dim_, 0.0));
  act_rows_.assign(stack_, std::vector<double>(act_dim_, 0.0));
  obs_rows_.back() = first;
  assemble(obs);
}

void FrameStack::step(const std::vector<double>& action, Transition& out) {
  inner_->step(action, out);
  // Record the action as the env applied it: clipped to the action box, as the reference's agent does.
  const Box& a = inner_->action_space();
  std::vector<double> applied(action.size());
  for (size_t i = 0; i < action.size(); ++i) applied[i] = std::clamp(action[i], a.low[i], a.high[i]);
  obs_rows_.pop_front();
  obs_rows_.push_back(out.obs);
  act_rows_.pop_front();
  act_rows_.push_back(applied);
  assemble(out.obs);
}

}  // namespace sapps
