// SPDX-License-Identifier: MIT
// Bindings of include/dualmotor/core/friction.hpp: the static friction maps (vectorised over
// numpy arrays), the LuGre model (stepping and whole-array runs) and the least-squares fit.
#include <dualmotor/core/friction.hpp>

#include "common.hpp"

namespace dualmotor::py_bindings {

namespace {

using S = double;

/// Adds the vectorised `torque(w, load)` and `max_torque(load_max, w_max)` of a static model.
template <typename M>
void def_static_model(py::class_<M>& cls, const char* section) {
  cls.def(
      "torque",
      [](const M& f, py::array_t<S> w, py::array_t<S> load) {
        return py::vectorize([&f](S a, S b) { return f.torque(a, b); })(w, load);
      },
      py::arg("w"), py::arg("load") = 0.0,
      "Friction torque, signed with the motion (opposes it: tau * w >= 0).\n\n"
      "Parameters\n----------\nw : float or numpy.ndarray\n    Shaft speed [rad/s].\n"
      "load : float or numpy.ndarray\n    Load on the gear mesh [N]; only |load| matters.\n\n"
      "Returns\n-------\nfloat or numpy.ndarray\n    Friction torque [N m] (broadcast shape).");
  cls.def("max_torque", &M::max_torque, py::arg("load_max"), py::arg("w_max"),
          "Bound on |torque| for |w| <= w_max [rad/s] and |load| <= load_max [N] [N m].");
  def_validation(cls, [section](const M& f) {
    Validation v;
    f.validate(v, section);
    return v;
  });
}

}  // namespace

void bind_friction(py::module_& m) {
  {
    StructBinder<TanhFriction<S>> b(
        m, "TanhFriction",
        "The paper's friction model tau_f = (b|w| + c + d|F|) tanh(w/w_s) (paper eq. friction).\n\n"
        "Odd in w, zero at w = 0, dissipative for b, c, d >= 0. The compensator's model.");
    b.fields();
    auto& cls = b.finish();
    def_static_model(cls, "tanh_friction");
  }
  {
    StructBinder<CoulombViscous<S>> b(
        m, "CoulombViscous",
        "Coulomb plus viscous friction tau = Fc sgn(w) + b w (load ignored).\n\n"
        "sgn is the exact sign when w_s == 0, the smooth tanh(w/w_s) when w_s > 0.");
    b.fields();
    auto& cls = b.finish();
    def_static_model(cls, "coulomb_viscous");
  }
  {
    StructBinder<Stribeck<S>> b(
        m, "Stribeck",
        "Stribeck friction with load-dependent dry part:\n"
        "tau = (Fc' + (Fs' - Fc') exp(-(|w|/ws)^delta)) sign(w) + b w, Fc' = Fc + mu_load |F|.");
    b.fields();
    auto& cls = b.finish();
    def_static_model(cls, "stribeck");
  }
  {
    StructBinder<LuGreConfig<S>> b(m, "LuGreConfig",
                                   "Parameters of the dynamic LuGre friction model (see LuGre).");
    b.fields();
    auto& cls = b.finish();
    cls.def("stribeck", &LuGreConfig<S>::stribeck,
            "The static curve (Stribeck) the model settles to at constant speed.");
    cls.def("passivity_condition", &LuGreConfig<S>::passivity_condition,
            "True when sigma1 (Fs - Fc) <= b Fc (sufficient for passivity from w to tau).");
    def_validation(cls, [](const LuGreConfig<S>& c) { return c.validate(); });
  }

  py::class_<LuGre<S>>(
      m, "LuGre",
      "Dynamic LuGre friction with bristle state z [rad].\n\n"
      "g(w) = Fc' + (Fs' - Fc') exp(-(|w|/ws)^delta); dz/dt = w - sigma0 |w| z / g(w);\n"
      "tau = sigma0 z + sigma1 dz/dt + b w. `step` integrates z exactly for constant w over the\n"
      "step and returns the mean torque over the step.")
      .def(py::init([](const LuGreConfig<S>& cfg) {
             throw_if_invalid(cfg.validate());
             return LuGre<S>(cfg);
           }),
           py::arg("config") = LuGreConfig<S>{},
           "Model with parameters `config` (ValueError when invalid), bristles relaxed (z = 0).")
      .def("reset", &LuGre<S>::reset, py::arg("z") = 0.0, "Sets the bristle deflection z [rad].")
      .def("step", &LuGre<S>::step, py::arg("w"), py::arg("load"), py::arg("dt"),
           "Advances by dt at constant speed and load.\n\n"
           "Parameters\n----------\nw : float\n    Shaft speed [rad/s].\nload : float\n"
           "    Mesh load [N].\ndt : float\n    Time step [s].\n\n"
           "Returns\n-------\nfloat\n    Mean friction torque over the step [N m]. Non-finite "
           "input or dt <= 0 leaves the state unchanged.")
      .def(
          "run",
          [](LuGre<S>& f, const py::handle& w, const py::handle& load, S dt) {
            check_dt(dt);
            auto wa = as_vector(w, "w");
            auto la = as_vector(load, "load");
            const auto n = static_cast<std::size_t>(wa.shape(0));
            if (la.shape(0) != wa.shape(0) && la.shape(0) != 1) {
              throw py::value_error("load must have the length of w (" + std::to_string(n) +
                                    ") or length 1, got " + std::to_string(la.shape(0)));
            }
            auto out = new_vector(n);
            const S* wp = wa.data();
            const S* lp = la.data();
            const bool scalar_load = la.shape(0) == 1;
            S* op = out.mutable_data();
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < n; ++i)
                op[i] = f.step(wp[i], lp[scalar_load ? 0 : i], dt);
            }
            return out;
          },
          py::arg("w"), py::arg("load"), py::arg("dt"),
          "Steps the model over a speed sequence (in C++, without the GIL).\n\n"
          "Parameters\n----------\nw : array_like, shape (n,)\n    Speeds [rad/s], one per "
          "step.\nload : array_like, shape (n,) or (1,)\n    Mesh loads [N].\ndt : float\n"
          "    Time step [s].\n\nReturns\n-------\nnumpy.ndarray, shape (n,)\n    Mean torque "
          "of each step [N m].")
      .def("torque", &LuGre<S>::torque, py::arg("w"), py::arg("load"),
           "Instantaneous torque for the current z [N m].")
      .def("steady_state_torque", &LuGre<S>::steady_state_torque, py::arg("w"), py::arg("load"),
           "Torque at constant speed: the Stribeck curve with the same parameters [N m].")
      .def("max_torque", &LuGre<S>::max_torque, py::arg("load_max"), py::arg("w_max"),
           "Bound on |torque| for |w| <= w_max, |load| <= load_max [N m].")
      .def_property_readonly("z", &LuGre<S>::z, "Bristle deflection [rad]")
      .def_property_readonly("stored_energy", &LuGre<S>::stored_energy,
                             "sigma0 z^2 / 2 stored in the bristles [J]")
      .def_property_readonly(
          "config", [](const LuGre<S>& f) { return f.config(); }, "Parameters (a copy)")
      .def("__repr__", [](const LuGre<S>& f) {
        return "LuGre(z=" + repr_of(f.z()) + ", config=" + repr_of(f.config()) + ")";
      });

  {
    StructBinder<FitResult<S>> b(m, "FitResult", "Result of fit_tanh_friction.");
    b.fields();
    b.finish();
  }

  m.def(
      "fit_tanh_friction",
      [](const py::handle& w, const py::handle& load, const py::handle& tau, S w_s) {
        auto wa = as_vector(w, "w");
        auto la = as_vector(load, "load");
        auto ta = as_vector(tau, "tau");
        if (la.shape(0) != wa.shape(0) || ta.shape(0) != wa.shape(0)) {
          throw py::value_error("w, load and tau must have the same length, got " +
                                std::to_string(wa.shape(0)) + ", " + std::to_string(la.shape(0)) +
                                ", " + std::to_string(ta.shape(0)));
        }
        if (!(std::isfinite(w_s) && w_s > 0.0)) {
          throw py::value_error("w_s = " + std::to_string(w_s) +
                                " is outside the valid range (0, inf)");
        }
        const auto n = static_cast<std::size_t>(wa.shape(0));
        const S* wp = wa.data();
        const S* lp = la.data();
        const S* tp = ta.data();
        py::gil_scoped_release release;
        return fit_tanh_friction<S>(wp, lp, tp, n, w_s);
      },
      py::arg("w"), py::arg("load"), py::arg("tau"), py::arg("w_s") = 1.0,
      "Least-squares fit of tau = (b|w| + c + d|F|) tanh(w/w_s) to samples.\n\n"
      "Parameters\n----------\nw : array_like, shape (n,)\n    Speeds [rad/s].\n"
      "load : array_like, shape (n,)\n    Loads [N].\ntau : array_like, shape (n,)\n"
      "    Measured friction torques [N m].\nw_s : float\n    Speed scale [rad/s].\n\n"
      "Returns\n-------\nFitResult\n    Parameters, residual, standard errors; ok = False when "
      "the data do not determine b, c, d (check it).");
}

}  // namespace dualmotor::py_bindings
