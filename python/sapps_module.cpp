// The `sapps._sapps` extension: sapps's envs for Python (pybind11). The Gymnasium layer and the space
// objects are Python (python/sapps/__init__.py); this file moves numbers and lists the env ids.
//
//  gym_ids() -> [(id, preset, seconds_per_step)]   every task's Gymnasium ids (exp/task_registry.hpp)
//  Env(preset, overrides, config_dir, stack)   one env:  reset(seed) -> (obs, info), step(a) -> 5-tuple
//  VectorEnv(preset, overrides, config_dir, n, threads, stack)
//      step(actions) -> (obs, rewards, terminated, truncated, infos): obs, rewards and the flags are
//      numpy views of buffers this object owns (no copy), rewritten in place by the next step; infos
//      is a dict of arrays with their "_key" masks; ended envs are reset at once (autoreset) and
//      infos["final_observation"] holds their last observations (infos["_final_observation"] the mask).
//  Policy(path)   a deployed .sapps actor (python/policy_binding.cpp)
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/error.hpp"
#include "exp/env_presets.hpp"
#include "exp/task_registry.hpp"
#include "envs/vector_env.hpp"
#include "python/arrays.hpp"
#include "python/policy_binding.hpp"

namespace py = pybind11;
using namespace sapps;
using sapps::python::copy_array;

namespace {

py::dict info_dict(const Info& info) {
  py::dict d;
  for (const auto& [key, value] : info.items()) d[py::str(key)] = value;
  return d;
}

// The infos of N envs as one dict in Gymnasium's layout: key → array of N values (NaN where an env
// lacks the key) and "_key" → which envs have it; keys in the order the envs first give them.
py::dict info_arrays(const std::vector<Info>& infos) {
  std::vector<std::string> keys;
  for (const Info& info : infos)
    for (const auto& kv : info.items())
      if (std::find(keys.begin(), keys.end(), kv.first) == keys.end()) keys.push_back(kv.first);
  py::dict d;
  for (const std::string& k : keys) {
    py::array_t<double> a(py::ssize_t(infos.size()));
    py::array_t<bool> has(py::ssize_t(infos.size()));
    for (size_t i = 0; i < infos.size(); ++i) {
      has.mutable_data()[i] = infos[i].has(k);
      a.mutable_data()[i] = infos[i].has(k) ? infos[i].get(k) : std::nan("");
    }
    d[py::str(k)] = a;
    d[py::str("_" + k)] = has;
  }
  return d;
}

py::dict box_dict(const Box& b) {
  py::dict d;
  d["shape"] = py::tuple(py::cast(b.shape));
  d["low"] = copy_array(b.low);
  d["high"] = copy_array(b.high);
  d["dtype"] = b.dtype;
  return d;
}

class PyEnv {
 public:
  PyEnv(const std::string& preset, const std::vector<std::string>& overrides, const std::string& config_dir, int stack)
      : p_(make_preset_env(preset, overrides, config_dir, 0, stack)) {}

  py::tuple reset(std::optional<uint64_t> seed) {
    std::vector<double> obs;
    Info info;
    p_.env->reset(seed, obs, info);
    return py::make_tuple(copy_array(obs), info_dict(info));
  }

  py::tuple step(const py::handle& action) {
    const std::vector<double> a = sapps::python::read_finite(action, p_.env->action_space().size(), "action");
    p_.env->step(a, t_);
    return py::make_tuple(copy_array(t_.obs), t_.reward, t_.terminated, t_.truncated, info_dict(t_.info));
  }

  py::dict observation_space() const { return box_dict(p_.env->observation_space()); }
  py::dict action_space() const { return box_dict(p_.env->action_space()); }
  const std::string& kind() const { return p_.kind; }
  uint64_t preset_seed() const { return p_.seed; }

 private:
  PresetEnv p_;
  Transition t_;
};

class PyVectorEnv {
 public:
  PyVectorEnv(const std::string& preset, const std::vector<std::string>& overrides, const std::string& config_dir, int n,
              int threads, int stack) {
    if (n < 1 || n > 4096) throw ConfigError("num_envs", "must be in [1, 4096], got " + std::to_string(n));
    PresetEnvs p = make_preset_envs(preset, overrides, config_dir, n, stack);  // one model for the n envs
    kind_ = p.kind;
    envs_ = std::make_unique<VectorEnv>(std::move(p.envs), threads);
    obs_dim_ = envs_->observation_space().size();
    act_dim_ = envs_->action_space().size();
    obs_.resize(size_t(n) * obs_dim_);
    rewards_.resize(size_t(n));
    terminated_.resize(size_t(n));
    truncated_.resize(size_t(n));
  }

  int size() const { return envs_->size(); }

  // Views of this object's buffers: valid while it lives (each holds a reference to it).
  py::array obs_view(py::object self) {
    return py::array_t<double>({py::ssize_t(size()), py::ssize_t(obs_dim_)}, obs_.data(), self);
  }
  py::array rewards_view(py::object self) { return py::array_t<double>({py::ssize_t(size())}, rewards_.data(), self); }
  py::array terminated_view(py::object self) {
    return py::array(py::dtype("bool"), {py::ssize_t(size())}, {py::ssize_t(1)}, terminated_.data(), self);
  }
  py::array truncated_view(py::object self) {
    return py::array(py::dtype("bool"), {py::ssize_t(size())}, {py::ssize_t(1)}, truncated_.data(), self);
  }

  py::tuple reset(py::object self, std::optional<uint64_t> seed) {
    std::vector<double> obs;
    std::vector<Info> infos;
    envs_->reset(seed, obs, infos);
    std::copy(obs.begin(), obs.end(), obs_.begin());
    return py::make_tuple(obs_view(self), info_arrays(infos));
  }

  py::tuple step(py::object self, const py::handle& actions) {
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(actions);
    if (!a || a.ndim() != 2 || a.shape(0) != size() || a.shape(1) != act_dim_)
      throw py::value_error("actions must have shape (" + std::to_string(size()) + ", " + std::to_string(act_dim_) + ")");
    for (int i = 0; i < size(); ++i)
      sapps::python::read_finite(py::array_t<double>(act_dim_, a.data() + size_t(i) * act_dim_), act_dim_, "action", i);
    std::vector<double> flat(a.data(), a.data() + a.size());
    {
      py::gil_scoped_release release;  // the envs step on the pool's threads
      envs_->step(flat, vs_);
    }
    std::copy(vs_.obs.begin(), vs_.obs.end(), obs_.begin());
    bool any_end = false;
    for (int i = 0; i < size(); ++i) {
      rewards_[size_t(i)] = vs_.rewards[size_t(i)];
      terminated_[size_t(i)] = vs_.terminated[size_t(i)];
      truncated_[size_t(i)] = vs_.truncated[size_t(i)];
      any_end = any_end || vs_.terminated[size_t(i)] || vs_.truncated[size_t(i)];
    }
    py::dict infos = info_arrays(vs_.infos);
    if (any_end) {
      // Gymnasium's layout: an object array of the ended envs' last observations (None elsewhere) and its mask.
      py::array_t<bool> mask(static_cast<py::ssize_t>(size()));
      py::list finals;
      for (int i = 0; i < size(); ++i) {
        const bool ended = vs_.terminated[size_t(i)] || vs_.truncated[size_t(i)];
        mask.mutable_data()[i] = ended;
        finals.append(ended ? py::object(copy_array(vs_.final_obs[size_t(i)])) : py::object(py::none()));
      }
      infos["final_observation"] = py::module_::import("numpy").attr("array")(finals, py::arg("dtype") = "object");
      infos["_final_observation"] = mask;
    }
    return py::make_tuple(obs_view(self), rewards_view(self), terminated_view(self), truncated_view(self), infos);
  }

  py::dict observation_space() const { return box_dict(envs_->observation_space()); }
  py::dict action_space() const { return box_dict(envs_->action_space()); }
  const std::string& kind() const { return kind_; }

 private:
  std::unique_ptr<VectorEnv> envs_;
  VectorStep vs_;
  int obs_dim_ = 0, act_dim_ = 0;
  std::string kind_;
  std::vector<double> obs_, rewards_;
  std::vector<uint8_t> terminated_, truncated_;  // numpy bool is one byte
};

}  // namespace

PYBIND11_MODULE(_sapps, m) {
  m.doc() = "sapps envs (C++): use the sapps package (sapps.make, sapps.make_vec), not this module";
  // sapps's errors: bad input is ValueError (as Gymnasium users expect), files FileNotFoundError-like OSError.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ConfigError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const FileError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });
  py::class_<PyEnv>(m, "Env")
      .def(py::init<const std::string&, const std::vector<std::string>&, const std::string&, int>(), py::arg("preset"),
           py::arg("overrides"), py::arg("config_dir"), py::arg("stack") = 0)
      .def("reset", &PyEnv::reset, py::arg("seed") = py::none())
      .def("step", &PyEnv::step, py::arg("action"))
      .def_property_readonly("observation_space", &PyEnv::observation_space)
      .def_property_readonly("action_space", &PyEnv::action_space)
      .def_property_readonly("kind", &PyEnv::kind)
      .def_property_readonly("preset_seed", &PyEnv::preset_seed);
  py::class_<PyVectorEnv>(m, "VectorEnv")
      .def(py::init<const std::string&, const std::vector<std::string>&, const std::string&, int, int, int>(),
           py::arg("preset"), py::arg("overrides"), py::arg("config_dir"), py::arg("num_envs"), py::arg("threads") = 1,
           py::arg("stack") = 0)
      .def("reset", [](py::object self, std::optional<uint64_t> seed) { return self.cast<PyVectorEnv&>().reset(self, seed); },
           py::arg("seed") = py::none())
      .def("step", [](py::object self, const py::handle& a) { return self.cast<PyVectorEnv&>().step(self, a); },
           py::arg("actions"))
      .def_property_readonly("num_envs", &PyVectorEnv::size)
      .def_property_readonly("observation_space", &PyVectorEnv::observation_space)
      .def_property_readonly("action_space", &PyVectorEnv::action_space)
      .def_property_readonly("kind", &PyVectorEnv::kind);
  m.def("gym_ids", [] {
    std::vector<std::tuple<std::string, std::string, double>> ids;
    for (const GymId& g : gym_ids()) ids.emplace_back(g.id, g.preset, g.seconds_per_step);
    return ids;
  });
  sapps::python::bind_policy(m);
}
