// The parts of the module wbc._core, each bound by its own translation unit.
//
// A part registers the function that binds it with WBC_CORE_PART (at static initialisation);
// the module's init (bindings.cpp) calls every registered function in the order of their names,
// so that adding a part is adding a file.
#pragma once

#include <nanobind/nanobind.h>

#include <cstddef>
#include <string>
#include <vector>

namespace wbc {

// Raise ValueError "where: name must have `want` values, got `got`" unless they are equal: the
// one-line refusal of an argument of the wrong size.
inline void need_size(const std::string& where, const char* name, std::size_t got,
                      std::size_t want) {
  if (got != want)
    throw nanobind::value_error((where + ": " + name + " must have " + std::to_string(want) +
                                 " values, got " + std::to_string(got))
                                    .c_str());
}

// A copy of a C-contiguous array's values.
template <typename Array>
std::vector<double> values(const Array& a) {
  return std::vector<double>(a.data(), a.data() + a.size());
}

// The shape of an array as Python prints it, "(6, 7)" or "(6,)", for the messages that refuse
// an argument.
template <typename Array>
std::string shape_text(const Array& a) {
  std::string s = "(";
  for (std::size_t k = 0; k < a.ndim(); ++k) {
    if (k) s += ", ";
    s += std::to_string(a.shape(k));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// need(where, name, a, n): the array a has n values (need_size's refusal otherwise);
// need(where, name, a, rows, cols): a is (rows, cols), else ValueError "where: name must have
// shape (rows, cols), got (r, c)". The shape checks of every binding file.
template <typename Array>
void need(const std::string& where, const char* name, const Array& a, std::size_t n) {
  need_size(where, name, a.size(), n);
}

template <typename Array>
void need(const std::string& where, const char* name, const Array& a, std::size_t rows,
          std::size_t cols) {
  if (a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != cols)
    throw nanobind::value_error((where + ": " + name + " must have shape (" +
                                 std::to_string(rows) + ", " + std::to_string(cols) + "), got " +
                                 shape_text(a))
                                    .c_str());
}

using BindPart = void (*)(nanobind::module_&);

// Registers `bind` under `name` (unique); returns true, for the static initialiser below.
bool register_core_part(const char* name, BindPart bind);

// Calls every registered part's bind function on `m`, in the order of their names.
void bind_core_parts(nanobind::module_& m);

}  // namespace wbc

// At namespace scope in a part's translation unit: WBC_CORE_PART(plant, bind_plant);
#define WBC_CORE_PART(name, bind) \
  static const bool wbc_core_part_##name = ::wbc::register_core_part(#name, bind)
