// SPDX-License-Identifier: MIT
// Placeholder: nothing bound yet.
#include "common.hpp"

namespace dualmotor::py_bindings {

void bind_hw(py::module_& m) { (void)m; }

}  // namespace dualmotor::py_bindings
