#include "python/policy_binding.hpp"

#include <pybind11/numpy.h>

#include <string>
#include <vector>

#include "deploy/policy.hpp"
#include "python/arrays.hpp"

namespace sapps::python {

namespace py = pybind11;

namespace {

// One controller, as in C++: the env's raw observations in, clipped actions out; an AO policy keeps
// its frame stack, so call reset() at each episode start.
class PyPolicy {
 public:
  explicit PyPolicy(const std::string& path) : policy_(Policy::load(path)), action_(size_t(policy_.action_dim())) {}

  py::array_t<double> act(const py::handle& obs) {
    const std::vector<double> o = read_finite(obs, policy_.obs_dim(), "observation");
    policy_.act(o.data(), action_.data());
    return copy_array(action_);
  }
  py::array_t<double> mean() const {
    const auto& m = policy_.mean();
    return copy_array(std::vector<double>(m.begin(), m.begin() + policy_.action_dim()));
  }
  void reset() { policy_.reset(); }
  void prepare() { policy_.prepare(); }
  int obs_dim() const { return policy_.obs_dim(); }
  int action_dim() const { return policy_.action_dim(); }
  int stack() const { return policy_.stack(); }

 private:
  Policy policy_;
  std::vector<double> action_;
};

}  // namespace

void bind_policy(py::module_& m) {
  py::class_<PyPolicy>(m, "Policy", "A .sapps policy (sapps export): deterministic, clipped actions without LibTorch")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def("act", &PyPolicy::act, py::arg("observation"), "the env's raw observation -> the action, clipped to the box")
      .def("reset", &PyPolicy::reset, "a new episode: the next act() starts the frame stack afresh")
      .def("prepare", &PyPolicy::prepare, "the next act()'s work that needs no observation (optional)")
      .def_property_readonly("mean", &PyPolicy::mean, "mu of the last act(), before the clip")
      .def_property_readonly("obs_dim", &PyPolicy::obs_dim)
      .def_property_readonly("action_dim", &PyPolicy::action_dim)
      .def_property_readonly("stack", &PyPolicy::stack);
}

}  // namespace sapps::python
