// SPDX-License-Identifier: MIT
// Bindings of include/dualmotor/core: parameters, kinematics, dynamics, capabilities.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>

#include <dualmotor/core/capabilities.hpp>

#include "common.hpp"

namespace dualmotor::py_bindings {

void bind_core(py::module_& m) {
  using S = double;

  StructBinder<MotorParams<S>>(m, "MotorParams",
                               "One motor line: motor, driver limits and motor gearbox.\n\n"
                               "Torques and speeds at the motor shaft, SI units.")
      .fields()
      .finish()
      .def("no_load_speed", &MotorParams<S>::no_load_speed, "Speed at zero torque, V/kt [rad/s]")
      .def("max_speed_at", &MotorParams<S>::max_speed_at, py::arg("torque"),
           "Largest speed at which `torque` [N m] is available [rad/s]")
      .def("usable_peak_torque", &MotorParams<S>::usable_peak_torque,
           "Peak torque allowed by driver and gearbox [N m]");

  StructBinder<BrakeParams<S>>(m, "BrakeParams", "Disk brake on the EM2 line.").fields().finish();

  StructBinder<ActuatorParams<S>>(
      m, "ActuatorParams",
      "Parameters of a dual-motor actuator (paper section III), SI units.\n\n"
      "Use `prototype_params()` for the paper's prototype; `validate()` lists every problem.")
      .fields()
      .finish()
      .def(
          "validate",
          [](const ActuatorParams<S>& p) {
            const Validation v = p.validate();
            std::vector<std::string> out;
            char buf[512];
            for (const Issue& i : v) {
              i.format(buf, sizeof buf);
              out.emplace_back(buf);
            }
            return out;
          },
          "Every problem as a message naming the field, its value and the valid range "
          "(empty list when valid).")
      .def(
          "check", [](const ActuatorParams<S>& p) { throw_if_invalid(p.validate()); },
          "Raises ValueError listing every problem when the parameters are invalid.");

  m.def("prototype_params", &prototype_params<S>,
        "The paper's prototype parameter set (docs/assumptions.md explains assumed values).");

  py::class_<Kinematics<S>> kinematics(
      m, "Kinematics",
      "Differential kinematics v0/r = w1/R1 + w2/R2 and static forces.\n\n"
      "Functions accept numpy arrays (vectorised).");
  readonly_fields(kinematics, /*repr=*/false);
  kinematics
      .def(py::init([](const ActuatorParams<S>& p) {
             throw_if_invalid(p.validate());
             return Kinematics<S>(p);
           }),
           py::arg("params"))
      .def(
          "output_speed",
          [](const Kinematics<S>& k, py::array_t<S> w1, py::array_t<S> w2) {
            return py::vectorize([&k](S a, S b) { return k.output_speed(a, b); })(w1, w2);
          },
          py::arg("w1"), py::arg("w2"), "Strap speed [m/s] from motor speeds [rad/s].")
      .def(
          "w2_from",
          [](const Kinematics<S>& k, py::array_t<S> v0, py::array_t<S> w1) {
            return py::vectorize([&k](S a, S b) { return k.w2_from(a, b); })(v0, w1);
          },
          py::arg("v0"), py::arg("w1"), "EM2 speed [rad/s] for output speed v0 and EM1 speed w1.")
      .def(
          "w1_from",
          [](const Kinematics<S>& k, py::array_t<S> v0, py::array_t<S> w2) {
            return py::vectorize([&k](S a, S b) { return k.w1_from(a, b); })(v0, w2);
          },
          py::arg("v0"), py::arg("w2"), "EM1 speed [rad/s] for output speed v0 and EM2 speed w2.")
      .def(
          "nullspace",
          [](const Kinematics<S>& k) {
            S a, b;
            k.nullspace(a, b);
            return py::make_tuple(a, b);
          },
          "Direction (dw1, dw2) = (R1, -R2) that leaves v0 unchanged.")
      .def("force_from_tau1", &Kinematics<S>::force_from_tau1, py::arg("tau1"),
           "Strap force [N] held by EM1's torque [N m].")
      .def("force_from_tau2", &Kinematics<S>::force_from_tau2, py::arg("tau2"),
           py::arg("tau_brake") = 0.0, py::arg("w2") = 0.0,
           "Strap force [N] from EM2's torque and the brake (R2 (tau2 - tau_B sign(w2)) / r).")
      .def("__repr__", [](const Kinematics<S>& k) {
        return "Kinematics(R1=" + std::to_string(k.R1) + ", R2=" + std::to_string(k.R2) +
               ", r=" + std::to_string(k.r) + ")";
      });

  StructBinder<DynamicsInput<S>>(m, "DynamicsInput", "Inputs of the 2-DOF model.")
      .fields()
      .finish();

  py::class_<Dynamics<S>>(m, "Dynamics",
                          "2-DOF model H q' = -D q + B u with q = (v0, w1) (docs/model.md).")
      .def(py::init([](const ActuatorParams<S>& p, S mass) {
             throw_if_invalid(p.validate());
             return Dynamics<S>(p, mass);
           }),
           py::arg("params"), py::arg("mass") = -1.0,
           "mass [kg] overrides params.output_mass when >= 0.")
      .def_property_readonly("H", &Dynamics<S>::H, "Inertia matrix (2x2)")
      .def_property_readonly("D", &Dynamics<S>::D, "Damping matrix (2x2, symmetric)")
      .def_property_readonly("B", &Dynamics<S>::B, "Input matrix (2x3)")
      .def_property_readonly("mass", &Dynamics<S>::mass, "Output mass m [kg]")
      .def(
          "derivative",
          [](const Dynamics<S>& d, const Eigen::Matrix<S, 2, 1>& q, const DynamicsInput<S>& in) {
            return Eigen::Matrix<S, 2, 1>(d.derivative(q, in));
          },
          py::arg("q"), py::arg("inputs"), "q' = (v0', w1') [m/s^2, rad/s^2].")
      .def("kinetic_energy", &Dynamics<S>::kinetic_energy, py::arg("q"), "1/2 q^T H q [J]")
      .def("rayleigh", &Dynamics<S>::rayleigh, py::arg("q"), "1/2 q^T D q [W]")
      .def("w2", &Dynamics<S>::w2, py::arg("q"), "EM2 speed of state q [rad/s]")
      .def("hf_acceleration", &Dynamics<S>::hf_acceleration, py::arg("v0"), py::arg("tau1"),
           py::arg("force"), "HF reduced model dv0/dt [m/s^2]")
      .def("hs_acceleration", &Dynamics<S>::hs_acceleration, py::arg("v0"), py::arg("w2"),
           py::arg("tau2"), py::arg("tau_brake"), py::arg("force"),
           "HS reduced model dv0/dt [m/s^2]")
      .def("hf_mass", &Dynamics<S>::hf_mass, "m + I1 R1^2/r^2 [kg]")
      .def("hs_mass", &Dynamics<S>::hs_mass, "m + I2 R2^2/r^2 [kg]");

  py::class_<Capabilities<S>> caps(m, "Capabilities", "What the actuator can do (SI units).");
  readonly_fields(caps);
  m.def(
      "capabilities",
      [](const ActuatorParams<S>& p) {
        throw_if_invalid(p.validate());
        return capabilities(p);
      },
      py::arg("params"), "HF/HS force, speed and reflected inertia computed from parameters.");
}

}  // namespace dualmotor::py_bindings
