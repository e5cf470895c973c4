// SPDX-License-Identifier: MIT
// Bindings of include/dualmotor/control/filters.hpp: the filters stepped one sample at a time
// or run over a whole numpy array in C++ (GIL released).
#include <dualmotor/control/filters.hpp>

#include "common.hpp"

namespace dualmotor::py_bindings {

namespace {

using S = double;

/// Adds step/run/value/rejected/config/__repr__ to a filter class F.
template <typename F>
void def_filter(py::class_<F>& cls, const char* name) {
  cls.def("step", &F::step, py::arg("x"), py::arg("dt"),
          "One sample.\n\nParameters\n----------\nx : float\n    Input sample [unit of x].\n"
          "dt : float\n    Time since the previous sample [s].\n\nReturns\n-------\nfloat\n"
          "    Output after this sample. A non-finite x or dt <= 0 is rejected (state held, "
          "`rejected` set).");
  cls.def(
      "run",
      [](F& f, const py::handle& x, S dt) {
        check_dt(dt);
        auto xa = as_vector(x, "x");
        const auto n = static_cast<std::size_t>(xa.shape(0));
        auto out = new_vector(n);
        const S* xp = xa.data();
        S* op = out.mutable_data();
        {
          py::gil_scoped_release release;
          for (std::size_t i = 0; i < n; ++i) op[i] = f.step(xp[i], dt);
        }
        return out;
      },
      py::arg("x"), py::arg("dt"),
      "Filters a whole sequence sampled every dt (in C++, without the GIL), continuing from the "
      "current state.\n\nParameters\n----------\nx : array_like, shape (n,)\n    Input samples.\n"
      "dt : float\n    Sample period [s], > 0.\n\nReturns\n-------\nnumpy.ndarray, shape (n,)\n"
      "    Output after each sample.");
  cls.def_property_readonly("value", &F::value, "Current output");
  cls.def_property_readonly("rejected", &F::rejected, "True when the last sample was rejected");
  cls.def_property_readonly(
      "config", [](const F& f) { return f.config(); }, "Parameters (a copy)");
  const std::string cname = name;
  cls.def("__repr__", [cname](const F& f) {
    return cname + "(value=" + repr_of(f.value()) + ", config=" + repr_of(f.config()) + ")";
  });
}

template <typename F, typename C>
F make_filter(const C& cfg, const char* section) {
  Validation v;
  cfg.validate(v, section);
  throw_if_invalid(v);
  return F(cfg);
}

}  // namespace

void bind_filters(py::module_& m) {
  {
    StructBinder<FirstOrderConfig<S>> b(m, "FirstOrderConfig",
                                        "First-order filter parameters (LowPass1, HighPass1).");
    b.fields();
    auto& cls = b.finish();
    def_validation(cls, [](const FirstOrderConfig<S>& c) { return c.validate(); });
  }
  {
    StructBinder<DerivativeConfig<S>> b(m, "DerivativeConfig", "Filtered derivative parameters.");
    b.fields();
    auto& cls = b.finish();
    def_validation(cls, [](const DerivativeConfig<S>& c) { return c.validate(); });
  }
  {
    StructBinder<SecondOrderConfig<S>> b(m, "SecondOrderConfig",
                                         "Second-order low-pass parameters (LowPass2).");
    b.fields();
    auto& cls = b.finish();
    def_validation(cls, [](const SecondOrderConfig<S>& c) { return c.validate(); });
    cls.def(
        "validate_rate",
        [](const SecondOrderConfig<S>& c, S dt) {
          Validation v;
          c.validate_rate(v, "filter", dt);
          return validation_list(v);
        },
        py::arg("dt"),
        "Problems of using the filter at sample period dt [s] (cutoff above Nyquist).");
  }

  {
    py::class_<LowPass1<S>> cls(
        m, "LowPass1",
        "First-order low-pass y' = 2 pi fc (x - y), discretised exactly for a held input (ZOH):\n"
        "y += (1 - exp(-2 pi fc dt)) (x - y). Stable at any dt.");
    cls.def(py::init(
                [](const FirstOrderConfig<S>& c) { return make_filter<LowPass1<S>>(c, "filter"); }),
            py::arg("config") = FirstOrderConfig<S>{}, "ValueError when config is invalid.");
    cls.def("reset", &LowPass1<S>::reset, py::arg("value") = 0.0, "Sets the output to value.");
    cls.def_property_readonly("time_constant", &LowPass1<S>::time_constant, "1/(2 pi fc) [s]");
    def_filter(cls, "LowPass1");
  }
  {
    py::class_<Derivative<S>> cls(
        m, "Derivative",
        "Filtered derivative tau y' + y = x' (ramp-invariant discretisation); the first sample "
        "after reset() primes it and returns 0.");
    cls.def(py::init([](const DerivativeConfig<S>& c) {
              return make_filter<Derivative<S>>(c, "derivative");
            }),
            py::arg("config") = DerivativeConfig<S>{}, "ValueError when config is invalid.");
    cls.def("reset", py::overload_cast<>(&Derivative<S>::reset),
            "Unprimed: the next sample only primes the filter.");
    cls.def("reset", py::overload_cast<S, S>(&Derivative<S>::reset), py::arg("x_prev"),
            py::arg("y") = 0.0, "Primed with previous input x_prev and output y.");
    cls.def_property_readonly("primed", &Derivative<S>::primed, "True once a sample was seen");
    def_filter(cls, "Derivative");
  }
  {
    py::class_<HighPass1<S>> cls(m, "HighPass1",
                                 "First-order high-pass tau y' + y = tau x', tau = 1/(2 pi fc).");
    cls.def(py::init([](const FirstOrderConfig<S>& c) {
              return make_filter<HighPass1<S>>(c, "filter");
            }),
            py::arg("config") = FirstOrderConfig<S>{}, "ValueError when config is invalid.");
    cls.def("reset", &HighPass1<S>::reset, py::arg("input") = 0.0,
            "Output 0 with the previous input set to `input`.");
    def_filter(cls, "HighPass1");
  }
  {
    py::class_<LowPass2<S>> cls(
        m, "LowPass2",
        "Second-order low-pass w^2 / (s^2 + 2 zeta w s + w^2), w = 2 pi fc, discretised exactly "
        "(ZOH matrix exponential). Stable at any dt; `above_nyquist` flags fc dt >= 0.5.");
    cls.def(py::init([](const SecondOrderConfig<S>& c) {
              return make_filter<LowPass2<S>>(c, "filter");
            }),
            py::arg("config") = SecondOrderConfig<S>{}, "ValueError when config is invalid.");
    cls.def("reset", &LowPass2<S>::reset, py::arg("value") = 0.0, "Output `value`, rate 0.");
    cls.def_property_readonly("rate", &LowPass2<S>::rate, "Output rate dy/dt [unit/s]");
    cls.def_property_readonly("above_nyquist", &LowPass2<S>::above_nyquist,
                              "True when the last dt had fc dt >= 0.5");
    def_filter(cls, "LowPass2");
  }
}

}  // namespace dualmotor::py_bindings
