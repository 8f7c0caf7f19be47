#pragma once
// sapps.Policy: a deployed `.sapps` actor (deploy/policy.hpp) in Python.
#include <pybind11/pybind11.h>

namespace sapps::python {

void bind_policy(pybind11::module_& m);

}  // namespace sapps::python
