#include "rl/policy_export.hpp"

#include "rl/networks.hpp"

namespace sapps {

namespace {

Activation activation_of(const std::string& name) { return name == "tanh" ? Activation::tanh : Activation::relu; }

void add_stack(PolicyModel& m, const DenseStack& s, LayerGroup group) {
  for (const auto& lin : s->layers) {
    DenseLayer l;
    l.group = group;
    l.in = int(lin->weight.size(1));
    l.out = int(lin->weight.size(0));
    l.activation = activation_of(s->activation);
    const torch::Tensor w = lin->weight.detach().contiguous().to(torch::kFloat32);
    const torch::Tensor b = lin->bias.detach().contiguous().to(torch::kFloat32);
    l.weight.assign(w.data_ptr<float>(), w.data_ptr<float>() + w.numel());
    l.bias.assign(b.data_ptr<float>(), b.data_ptr<float>() + b.numel());
    m.layers.push_back(std::move(l));
  }
}

}  // namespace

PolicyModel export_ppo_policy(const std::string& checkpoint, int state_dim, int action_dim, const PpoRun& run,
                              const std::vector<double>& low, const std::vector<double>& high, const std::string& source) {
  ActorCritic model = load_actor_critic(checkpoint, state_dim, action_dim, run);

  PolicyModel m;
  m.kind = run.stack > 0 ? PolicyKind::ao : PolicyKind::mlp;
  m.obs_dim = run.stack > 0 ? run.frame_obs_dim : state_dim;
  m.action_dim = action_dim;
  m.stack = run.stack;
  m.max_action = float(run.network.max_action);
  m.mean_offset = run.network.mean_offset == "last_action" ? MeanOffset::last_action : MeanOffset::none;
  m.obs_offset.assign(size_t(m.obs_dim), 0.0f);  // sapps's PPO reads raw observations
  m.obs_scale.assign(size_t(m.obs_dim), 1.0f);
  m.action_low.assign(low.begin(), low.end());
  m.action_high.assign(high.begin(), high.end());
  m.source = source;
  const Trunk& t = model->actor;
  if (t->mlp) {
    add_stack(m, t->mlp, LayerGroup::trunk);
  } else {
    add_stack(m, t->obs_head, LayerGroup::obs_head);
    add_stack(m, t->act_head, LayerGroup::act_head);
    add_stack(m, t->combiner, LayerGroup::combiner);
    if (t->lipsnet) {
      m.lipsnet_eps = float(t->lips_eps);
      if (t->global_k) {
        m.lipsnet = LipsNetKind::global;
        m.lipsnet_k = torch::nn::functional::softplus(t->k_param.detach()).item<float>();
      } else {
        m.lipsnet = LipsNetKind::local;
        add_stack(m, t->k_net, LayerGroup::k_net);
        DenseLayer k;
        k.group = LayerGroup::k_out;
        k.in = int(t->k_out->weight.size(1));
        k.out = 1;
        const torch::Tensor w = t->k_out->weight.detach().contiguous(), b = t->k_out->bias.detach().contiguous();
        k.weight.assign(w.data_ptr<float>(), w.data_ptr<float>() + w.numel());
        k.bias.assign(b.data_ptr<float>(), b.data_ptr<float>() + b.numel());
        m.layers.push_back(std::move(k));
      }
    }
  }
  DenseLayer mean;
  mean.group = LayerGroup::mean;
  mean.in = int(model->mu->weight.size(1));
  mean.out = action_dim;
  const torch::Tensor w = model->mu->weight.detach().contiguous(), b = model->mu->bias.detach().contiguous();
  mean.weight.assign(w.data_ptr<float>(), w.data_ptr<float>() + w.numel());
  mean.bias.assign(b.data_ptr<float>(), b.data_ptr<float>() + b.numel());
  m.layers.push_back(std::move(mean));
  validate_policy(m, checkpoint);
  return m;
}

}  // namespace sapps
