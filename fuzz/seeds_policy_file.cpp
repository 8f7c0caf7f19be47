// Writes a few valid policy files (ao, LipsNet-L, mlp actors; float32 and float16 weights; a mean offset) as the
// fuzzer's starting corpus.
#include <cmath>
#include <string>

#include "core/rng.hpp"
#include "deploy/policy_model.hpp"

using namespace sapps;

static DenseLayer layer(LayerGroup g, int in, int out, Activation a, Rng& rng) {
  DenseLayer l;
  l.group = g, l.in = in, l.out = out, l.activation = a;
  for (int k = 0; k < in * out; ++k) l.weight.push_back(float(rng.normal()));
  l.bias.assign(size_t(out), 0.5f);
  return l;
}

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string dir = argv[1];
  Rng rng(5, 0);
  PolicyModel ao;
  ao.kind = PolicyKind::ao, ao.obs_dim = 3, ao.action_dim = 2, ao.stack = 2, ao.max_action = 1;
  ao.obs_offset.assign(3, 0), ao.obs_scale.assign(3, 1), ao.action_low.assign(2, -1), ao.action_high.assign(2, 1);
  ao.layers = {layer(LayerGroup::obs_head, 6, 9, Activation::relu, rng), layer(LayerGroup::act_head, 4, 9, Activation::relu, rng),
               layer(LayerGroup::combiner, 18, 5, Activation::relu, rng), layer(LayerGroup::mean, 5, 2, Activation::none, rng)};
  ao.source = "seed";
  write_policy_file(dir + "/ao.sapps", ao);
  PolicyModel lips = ao;  // version 2: LipsNet-L's K-net on the combiner's input
  lips.lipsnet = LipsNetKind::local, lips.lipsnet_eps = 1e-4f;
  lips.layers.pop_back();
  lips.layers.push_back(layer(LayerGroup::k_net, 18, 4, Activation::tanh, rng));
  lips.layers.push_back(layer(LayerGroup::k_out, 4, 1, Activation::none, rng));
  lips.layers.push_back(ao.layers.back());
  write_policy_file(dir + "/lipsnet.sapps", lips);
  store_weights_as_f16(lips);  // version 3: binary16 weight matrices
  write_policy_file(dir + "/lipsnet_f16.sapps", lips);
  lips.mean_offset = MeanOffset::last_action;  // version 4: the integrator's mean offset
  write_policy_file(dir + "/lipsnet_f16_integrator.sapps", lips);
  PolicyModel mlp;
  mlp.obs_dim = 2, mlp.action_dim = 1;
  mlp.obs_offset.assign(2, 0), mlp.obs_scale.assign(2, 1), mlp.action_low = {-0.2f}, mlp.action_high = {0.2f};
  mlp.layers = {layer(LayerGroup::trunk, 2, 8, Activation::tanh, rng), layer(LayerGroup::trunk, 8, 8, Activation::relu, rng),
                layer(LayerGroup::mean, 8, 1, Activation::none, rng)};
  write_policy_file(dir + "/mlp.sapps", mlp);
  store_weights_as_f16(mlp);
  write_policy_file(dir + "/mlp_f16.sapps", mlp);
  return 0;
}
