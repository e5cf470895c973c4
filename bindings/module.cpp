// SPDX-License-Identifier: MIT
// The extension module dualmotor._dualmotor; each area registers itself (bind_*), in dependency
// order so that signatures name the Python types.
#include "common.hpp"
#include "dualmotor/core/time.hpp"

PYBIND11_MODULE(_dualmotor, m) {
  m.doc() = "dualmotor C++ core (use the `dualmotor` package, which re-exports this module)";
  m.attr("__version__") = DUALMOTOR_VERSION_STRING;
  // Integer time: stamps are microseconds on the controller clock.
  m.attr("TICKS_PER_SECOND") = dualmotor::kTicksPerSecond;
  m.attr("NO_STAMP") = dualmotor::kNoStamp;
  dualmotor::py_bindings::bind_core(m);
  dualmotor::py_bindings::bind_friction(m);
  dualmotor::py_bindings::bind_filters(m);
  dualmotor::py_bindings::bind_control(m);
  dualmotor::py_bindings::bind_sim(m);
  dualmotor::py_bindings::bind_campaign(m);
  dualmotor::py_bindings::bind_hw(m);
  // Last: wraps everything bound above (bindings/guards.cpp).
  dualmotor::py_bindings::install_object_guards(m);
}
