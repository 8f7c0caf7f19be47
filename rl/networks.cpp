#include "rl/networks.hpp"

#include <cmath>

#include "core/error.hpp"

namespace sapps {

namespace {

torch::Tensor activate(const torch::Tensor& x, const std::string& activation) {
  if (activation == "relu") return torch::relu(x);
  if (activation == "tanh") return torch::tanh(x);
  throw InputError("unknown activation '" + activation + "' (relu | tanh)");
}

// Orthogonal weights with gain √2 and zero biases for every Linear (the reference's re-initialisation).
void orthogonal_init(torch::nn::Module& m) {
  torch::NoGradGuard no_grad;
  for (auto& child : m.modules(/*include_self=*/false))
    if (auto* lin = child->as<torch::nn::Linear>()) {
      torch::nn::init::orthogonal_(lin->weight, std::sqrt(2.0));
      if (lin->bias.defined()) lin->bias.zero_();
    }
}

}  // namespace

DenseStackImpl::DenseStackImpl(const std::vector<int>& sizes, const std::string& act) : activation(act) {
  for (size_t i = 0; i + 1 < sizes.size(); ++i)
    layers.push_back(register_module("linear" + std::to_string(i), torch::nn::Linear(sizes[i], sizes[i + 1])));
}

torch::Tensor DenseStackImpl::forward(torch::Tensor x) {
  for (auto& l : layers) x = activate(l->forward(x), activation);
  return x;
}

TrunkImpl::TrunkImpl(const NetworkConfig& net, const StateLayout& l, bool use_lipsnet, const LipsNetConfig& lips,
                     bool global)
    : layout(l), lipsnet(use_lipsnet), global_k(global), lips_eps(lips.eps) {
  const int H = net.hidden;
  if (net.kind == "ao") {
    if (l.stack <= 0) throw InputError("network.kind = ao needs a frame-stacked state (env.stack > 0)");
    const int F = 2 * H / 3;
    obs_head = register_module("obs_head", DenseStack(std::vector<int>{l.obs_block(), H, H}, "relu"));
    act_head = register_module("act_head", DenseStack(std::vector<int>{l.stack * l.act_dim, H, H}, "relu"));
    combiner = register_module("combiner", DenseStack(std::vector<int>{2 * H, F, F, F}, "relu"));
    features_ = F;
    if (lipsnet) {
      if (global_k) {
        k_param = register_parameter("k", torch::full({1}, lips.k_init));
      } else {
        const int kh = lips.k_hidden;
        k_net = register_module("k_net", DenseStack(std::vector<int>{2 * H, kh, kh / 2}, "tanh"));
        k_out = register_module("k_out", torch::nn::Linear(kh / 2, 1));
      }
    }
  } else if (net.kind == "mlp") {
    if (use_lipsnet) throw InputError("LipsNet needs network.kind = ao (it wraps the combiner)");
    mlp = register_module("mlp", DenseStack(std::vector<int>{l.state_dim, H, H}, net.activation));
    features_ = H;
  } else {
    throw InputError("unknown network.kind '" + net.kind + "' (ao | mlp)");
  }
}

torch::Tensor TrunkImpl::forward(const torch::Tensor& state, torch::Tensor* k) {
  if (mlp) return mlp->forward(state);
  const int ob = layout.obs_block();
  const torch::Tensor x = torch::cat({obs_head->forward(state.narrow(1, 0, ob)),
                                      act_head->forward(state.narrow(1, ob, state.size(1) - ob))},
                                     1);
  if (!lipsnet) return combiner->forward(x);
  torch::Tensor f;  // f(x), from the same pass whose masks give ‖∂f/∂x‖_F
  const torch::Tensor jac = relu_mlp_jacobian_frobenius(combiner, x, &f, &combiner_gram).unsqueeze(1);
  const torch::Tensor kx = global_k ? torch::nn::functional::softplus(k_param).expand({x.size(0), 1})
                                    : torch::nn::functional::softplus(k_out->forward(k_net->forward(x)));
  if (k) *k = kx;
  return torch::tanh(kx * f / (jac + lips_eps));
}

torch::Tensor relu_mlp_jacobian_frobenius(const DenseStack& f, const torch::Tensor& x, torch::Tensor* value,
                                          GramCache* gram) {
  if (f->layers.empty()) throw InputError("jacobian: empty network");
  std::vector<torch::Tensor> weights, masks;
  torch::Tensor h = x;
  for (auto l : f->layers) {  // a holder copy shares the module
    const torch::Tensor z = l->forward(h);
    masks.push_back(z > 0);
    weights.push_back(l->weight);
    h = torch::relu(z);
  }
  if (value) *value = h;
  return torch::sqrt(relu_mlp_jacobian_sq_norm(weights, masks, gram).clamp_min(1e-30));
}

ActorCriticImpl::ActorCriticImpl(const NetworkConfig& n, const RegulariserConfig& reg, const LipsNetConfig& lips,
                                 const StateLayout& layout, int action_dim)
    : net(n) {
  const bool lipsnet = reg.kind == "lipsnet_g" || reg.kind == "lipsnet_l";
  actor = register_module("actor", Trunk(n, layout, lipsnet, lips, reg.kind != "lipsnet_l"));
  critic = register_module("critic", Trunk(n, layout, false, lips, true));
  mu = register_module("mu", torch::nn::Linear(actor->features(), action_dim));
  v = register_module("v", torch::nn::Linear(critic->features(), 1));
  log_std = register_parameter("log_std", torch::full({action_dim}, n.log_std_init));
  orthogonal_init(*this);
  torch::NoGradGuard no_grad;
  mu->weight.mul_(n.last_layer_scale);
  mu->bias.zero_();
  // LipsNet-L's initial K: the reference added k_init to the K-net's last bias and then erased it
  // with the orthogonal re-initialisation; here it is applied after it.
  if (actor->k_out) actor->k_out->bias.fill_(lips.k_init);
  if (n.mean_offset == "last_action") {
    if (layout.stack <= 0) throw InputError("network.mean_offset = last_action needs a frame-stacked AO state (env.stack > 0)");
    if (layout.act_dim != action_dim) throw InputError("network.mean_offset = last_action: the state's actions are not the policy's");
    last_action_at_ = layout.obs_block() + (layout.stack - 1) * layout.act_dim;  // the frames are oldest first
    // A marker in the checkpoint, so that --init-from refuses to mix an integrator with a plain actor.
    register_buffer("mean_offset_last_action", torch::ones({1}));
  } else if (n.mean_offset != "none") {
    throw InputError("unknown network.mean_offset '" + n.mean_offset + "' (none | last_action)");
  }
}

torch::Tensor ActorCriticImpl::mean(const torch::Tensor& state, torch::Tensor* k) {
  const torch::Tensor m = mu->forward(actor->forward(state, k));
  const torch::Tensor head = net.max_action > 0 ? net.max_action * torch::tanh(m) : m;
  if (last_action_at_ < 0) return head;
  return head + state.narrow(1, last_action_at_, head.size(1));
}

torch::Tensor ActorCriticImpl::value(const torch::Tensor& state) {
  return v->forward(critic->forward(state)).squeeze(1);
}

std::vector<torch::Tensor> ActorCriticImpl::k_parameters() {
  std::vector<torch::Tensor> out;
  if (actor->k_param.defined()) out.push_back(actor->k_param);
  if (actor->k_net) {
    for (auto& p : actor->k_net->parameters()) out.push_back(p);
    for (auto& p : actor->k_out->parameters()) out.push_back(p);
  }
  return out;
}

std::vector<torch::Tensor> ActorCriticImpl::other_parameters() {
  const auto ks = k_parameters();
  std::vector<torch::Tensor> out;
  for (auto& p : parameters()) {
    bool is_k = false;
    for (const auto& k : ks) is_k = is_k || p.is_same(k);
    if (!is_k) out.push_back(p);
  }
  return out;
}

}  // namespace sapps
