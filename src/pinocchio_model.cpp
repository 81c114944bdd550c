// The pinocchio.Model of a Python object (pinocchio_model.hpp), through Pinocchio's own
// boost.python converters (registered when the Python module pinocchio is imported).
#include "pinocchio_model.hpp"

#include <boost/python.hpp>
#include <pinocchio/multibody/model.hpp>
#include <stdexcept>

namespace wbc {

const PinocchioModel& model_from_python(PyObject* obj) {
  namespace bp = boost::python;
  bp::extract<const pinocchio::Model&> model(obj);
  if (!model.check())
    throw std::invalid_argument(
        "expected a pinocchio.Model (import pinocchio before building the compiled plant)");
  return model();
}

}  // namespace wbc
