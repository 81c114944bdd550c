// The pinocchio.Model a Python object holds, for the compiled plant (one model, built once by
// wbc.model.robot in Python).
#pragma once

#include <Python.h>

#include "plant.hpp"

namespace wbc {

// The model held by `obj`, a pinocchio.Model; std::invalid_argument otherwise. The reference
// lives as long as the Python object.
const PinocchioModel& model_from_python(PyObject* obj);

}  // namespace wbc
