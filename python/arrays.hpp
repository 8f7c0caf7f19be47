#pragma once
// Numbers between numpy and C++ for the extension: copies out, and checked vectors in (a 1-D float
// array of the right size with finite values, or ValueError naming the index).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace sapps::python {

inline pybind11::array_t<double> copy_array(const std::vector<double>& v) {
  pybind11::array_t<double> a(pybind11::ssize_t(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// name: what the values are ("action", "observation"); row ≥ 0: the env of a vector env.
inline std::vector<double> read_finite(const pybind11::handle& values, int size, const char* name, int row = -1) {
  namespace py = pybind11;
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(values);
  if (!a) throw py::value_error(std::string(name) + " must be a sequence of numbers");
  const std::string where = row >= 0 ? "env " + std::to_string(row) + ": " : "";
  if (a.ndim() > 1 || a.size() != size)
    throw py::value_error(where + name + " has " + std::to_string(a.size()) + " values, expected " + std::to_string(size));
  std::vector<double> v(a.data(), a.data() + a.size());
  for (int i = 0; i < size; ++i)
    if (!std::isfinite(v[size_t(i)])) {
      std::ostringstream msg;
      msg << where << name << "[" << i << "] = " << v[size_t(i)] << " is not finite";
      throw py::value_error(msg.str());
    }
  return v;
}

}  // namespace sapps::python
