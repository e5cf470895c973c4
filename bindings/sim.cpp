// SPDX-License-Identifier: MIT
// Bindings of include/dualmotor/sim/ and the dualmotor_sim library: simulator configuration,
// the simulated actuator, the recorder (as numpy arrays), scenarios (JSON <-> objects), the
// closed-loop runner, identification and the paper's experiments. Long runs release the GIL.
#include <dualmotor/sim/recorder_io.hpp>
#include <dualmotor/sim/runner.hpp>
#include <dualmotor/sim/sim.hpp>
#include <memory>
#include <optional>
#include <tuple>

#include "common.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/robot_io.hpp"
#include "dualmotor_sim/scenario_io.hpp"

namespace dualmotor::py_bindings {

namespace {

using S = double;
using namespace dualmotor::sim;  // NOLINT: a .cpp, not a header

/// The recorded columns as a dict name -> 1-D float64 array (copied, no per-sample objects).
py::dict recorder_dict(const Recorder<S>& rec) {
  const std::size_t rows = rec.rows();
  const std::size_t cols = rec.columns();
  std::vector<py::array_t<double>> arrays;
  std::vector<double*> ptrs;
  arrays.reserve(cols);
  for (std::size_t c = 0; c < cols; ++c) {
    arrays.push_back(new_vector(rows));
    ptrs.push_back(arrays.back().mutable_data());
  }
  {
    const BusyGuard busy({&rec}, "Recorder.to_dict");
    py::gil_scoped_release release;
    for (std::size_t r = 0; r < rows; ++r) {
      for (std::size_t c = 0; c < cols; ++c) ptrs[c][r] = static_cast<double>(rec.value(r, c));
    }
  }
  py::dict d;
  for (std::size_t c = 0; c < cols; ++c) {
    const char* name = rec.column_name(c);
    const std::string key =
        name != nullptr ? std::string(name) : "extra" + std::to_string(c - kColFixedCount);
    d[key.c_str()] = arrays[c];
  }
  return d;
}

std::vector<std::string> recorder_columns(const Recorder<S>& rec) {
  std::vector<std::string> out;
  for (std::size_t c = 0; c < rec.columns(); ++c) {
    const char* name = rec.column_name(c);
    out.emplace_back(name != nullptr ? std::string(name)
                                     : "extra" + std::to_string(c - kColFixedCount));
  }
  return out;
}

/// A scenario from a load result, or ValueError with the loader's field-path messages.
Scenario scenario_or_throw(const ScenarioLoad& l) {
  if (!l.ok) throw py::value_error(l.error);
  return l.scenario;
}

py::object json_module() { return py::module_::import("json"); }

Scenario scenario_from_dict(const py::dict& d) {
  const std::string text = json_module().attr("dumps")(d).cast<std::string>();
  return scenario_or_throw(parse_scenario(text, "dict"));
}

py::dict scenario_to_dict(const Scenario& s) {
  return json_module().attr("loads")(scenario_to_json(s));
}

std::string fixed_text(const char* p) { return std::string(p); }

void bind_config(py::module_& m) {
  py::enum_<PatientMode>(m, "PatientMode", "How the simulated patient moves.")
      .value("IMPOSED", PatientMode::kImposed, "Follows the trajectory (assistance)")
      .value("FREE", PatientMode::kFree, "Free body under gravity, strap and contact");

  py::class_<Trajectory>(m, "Trajectory",
                         "Imposed centre-of-mass trajectory: cubic Hermite through knots (t [s], "
                         "y [m], v [m/s]), at most 512.")
      .def(py::init<>())
      .def(py::init([](const py::handle& t, const py::handle& y, const py::handle& v) {
             auto ta = as_vector(t, "t");
             auto ya = as_vector(y, "y");
             auto va = as_vector(v, "v");
             if (ya.shape(0) != ta.shape(0) || va.shape(0) != ta.shape(0)) {
               throw py::value_error("t, y and v must have the same length");
             }
             Trajectory tr;
             for (py::ssize_t i = 0; i < ta.shape(0); ++i) {
               if (!tr.add(ta.at(i), ya.at(i), va.at(i))) {
                 throw py::value_error("knot " + std::to_string(i) +
                                       " rejected: times must increase, values be finite, at "
                                       "most 512 knots");
               }
             }
             return tr;
           }),
           py::arg("t"), py::arg("y"), py::arg("v"), "From knot arrays (ValueError if rejected).")
      .def("clear", &Trajectory::clear, "Removes every knot.")
      .def("add", &Trajectory::add, py::arg("t"), py::arg("y"), py::arg("v") = 0.0,
           "Appends a knot; False when full, non-finite or t not increasing.")
      .def("__len__", &Trajectory::size)
      .def_property_readonly("end_time", &Trajectory::end_time, "Time of the last knot [s]")
      .def(
          "evaluate",
          [](const Trajectory& tr, py::array_t<S> t) {
            auto y = py::vectorize([&tr](S x) {
              S a, b, c;
              tr.evaluate(x, a, b, c);
              return a;
            })(t);
            auto v = py::vectorize([&tr](S x) {
              S a, b, c;
              tr.evaluate(x, a, b, c);
              return b;
            })(t);
            auto acc = py::vectorize([&tr](S x) {
              S a, b, c;
              tr.evaluate(x, a, b, c);
              return c;
            })(t);
            return py::make_tuple(y, v, acc);
          },
          py::arg("t"), "(y [m], v [m/s], a [m/s^2]) at time(s) t [s] (vectorised).")
      .def(
          "to_dict",
          [](const Trajectory& tr) {
            std::vector<double> t, y, v;
            for (std::size_t i = 0; i < tr.size(); ++i) {
              t.push_back(tr[i].t);
              y.push_back(tr[i].y);
              v.push_back(tr[i].v);
            }
            py::dict d;
            d["t"] = t;
            d["y"] = y;
            d["v"] = v;
            return d;
          },
          "Knots as {'t': [...], 'y': [...], 'v': [...]}.")
      .def_static(
          "from_dict",
          [](const py::dict& d) {
            return py::type::of<Trajectory>()(d["t"], d["y"], d["v"]).cast<Trajectory>();
          },
          py::arg("data"), "Inverse of to_dict.")
      .def(py::pickle([](const py::object& self) { return py::dict(self.attr("to_dict")()); },
                      [](const py::dict& d) {
                        return py::type::of<Trajectory>().attr("from_dict")(d).cast<Trajectory>();
                      }))
      .def("__eq__",
           [](const py::object& a, const py::object& b) {
             return py::isinstance<Trajectory>(b) && a.attr("to_dict")().equal(b.attr("to_dict")());
           })
      .def("__repr__", [](const Trajectory& tr) {
        return "Trajectory(knots=" + std::to_string(tr.size()) +
               ", end_time=" + repr_of(tr.end_time()) + ")";
      });

  StructBinder<StrapConfig> strap(m, "StrapConfig", "Strap spring-damper.");
  strap.fields();
  def_validation(strap.finish(), [](const StrapConfig& c) {
    Validation v;
    c.validate(v, "strap");
    return v;
  });
  StructBinder<LineFrictionConfig>(m, "LineFrictionConfig", "True friction of a motor line.")
      .fields()
      .finish();
  StructBinder<BrakeServoConfig>(m, "BrakeServoConfig",
                                 "True brake: servo (rate limit, delay) and caliper torque map.")
      .fields()
      .finish()
      .def(
          "torque_at",
          [](const BrakeServoConfig& c, py::array_t<S> a) {
            return py::vectorize([&c](S x) { return c.torque_at(x); })(a);
          },
          py::arg("angle"), "Kinetic torque [N m] at servo angle(s) [rad] (vectorised).");
  StructBinder<TorqueLoopConfig>(m, "TorqueLoopConfig", "Driver current loop.").fields().finish();
  StructBinder<Em1DriverConfig>(m, "Em1DriverConfig", "ESCON-class EM1 driver.").fields().finish();
  StructBinder<PatientConfig>(m, "PatientConfig", "The simulated body on the strap.")
      .fields()
      .finish();
  StructBinder<HoldingBrakeConfig>(m, "HoldingBrakeConfig",
                                   "EM1's spring-applied holding brake (optional).")
      .fields()
      .finish();
  StructBinder<PlantConfig> plant(m, "PlantConfig", "The simulated mechanics.");
  // The trajectory is the scenario's, not the robot's: it is not in PlantConfig's field list
  // (robot files never carry it), so it is the one member bound here by hand.
  plant.fields().field("trajectory", &PlantConfig::trajectory, "Trajectory (imposed mode)");
  def_validation(plant.finish(), [](const PlantConfig& c) { return c.validate(); });
  StructBinder<EncoderConfig> enc(m, "EncoderConfig", "Simulated encoder.");
  enc.fields();
  enc.finish();
  StructBinder<LoadCellConfig> cell(m, "LoadCellConfig", "Simulated HX711-class load cell.");
  cell.fields();
  cell.finish();
  StructBinder<SimConfig> simc(m, "SimConfig", "Plant + sensors + noise seed.");
  simc.fields();
  def_validation(simc.finish(), [](const SimConfig& c) { return c.validate(); });

  m.def("prototype_plant_config", &prototype_plant_config,
        "The simulated prototype's true mechanics (docs/assumptions.md).");
  m.def("prototype_sim_config", &prototype_sim_config, py::arg("seed") = 1,
        "The simulated prototype with its sensors.");
}

void bind_actuator_sim(py::module_& m) {
  py::class_<Patient>(m, "Patient", "State of the simulated patient (read-only view).")
      .def_property_readonly("y", &Patient::y, "Centre-of-mass height [m]")
      .def_property_readonly("yd", &Patient::yd, "Centre-of-mass speed [m/s]")
      .def_property_readonly("mode", &Patient::mode, "PatientMode")
      .def_property_readonly("fallen", &Patient::fallen, "Legs gave way")
      .def_property_readonly("fall_instant", &Patient::fall_instant, "[s]")
      .def_property_readonly("last_contact_force", &Patient::last_contact_force, "[N]")
      .def_property_readonly("last_leg_force", &Patient::last_leg_force, "[N]")
      .def_property_readonly("mechanical_energy", &Patient::mechanical_energy, "[J]");

  py::class_<Plant>(m, "Plant", "True state of the simulated mechanics (read-only view).")
      .def_property_readonly("time", &Plant::time, "[s]")
      .def_property_readonly("steps", &Plant::steps, "Physics steps taken")
      .def_property_readonly("theta1", &Plant::theta1, "EM1 angle [rad]")
      .def_property_readonly("theta2", &Plant::theta2, "EM2 angle [rad]")
      .def_property_readonly("w1", &Plant::w1, "EM1 speed [rad/s]")
      .def_property_readonly("w2", &Plant::w2, "EM2 speed [rad/s]")
      .def_property_readonly("x0", &Plant::x0, "Strap position [m]")
      .def_property_readonly("v0", &Plant::v0, "Strap speed [m/s]")
      .def_property_readonly("tau1", &Plant::tau1, "EM1 torque applied [N m]")
      .def_property_readonly("tau2", &Plant::tau2, "EM2 torque applied [N m]")
      .def_property_readonly("friction1", &Plant::friction1, "EM1-line friction [N m]")
      .def_property_readonly("friction2", &Plant::friction2, "EM2-line friction [N m]")
      .def_property_readonly("strap_tension", &Plant::strap_tension, "True tension [N]")
      .def_property_readonly("brake_torque", &Plant::brake_torque, "Brake torque magnitude [N m]")
      .def_property_readonly("stuck", &Plant::stuck, "Brake holds (w2 = 0)")
      .def_property_readonly("brake_capacity", &Plant::brake_capacity, "Kinetic capacity [N m]")
      .def_property_readonly("energy", &Plant::energy, "Stored mechanical energy [J]")
      .def_property_readonly("input_work", &Plant::input_work, "Motor work [J]")
      .def_property_readonly("brake_work", &Plant::brake_work, "Brake work [J]")
      .def_property_readonly("nonfinite_commands", &Plant::nonfinite_commands,
                             "Non-finite command values replaced")
      .def_property_readonly("patient", py::overload_cast<>(&Plant::patient, py::const_),
                             py::return_value_policy::reference_internal, "Patient view")
      .def_property_readonly(
          "config", [](const Plant& p) { return p.config(); }, "PlantConfig (a copy)");

  py::enum_<SensorId>(m, "SensorId", "A simulated sensor.")
      .value("ENCODER1", SensorId::kEncoder1)
      .value("ENCODER2", SensorId::kEncoder2)
      .value("LOAD_CELL", SensorId::kLoadCell);

  py::class_<SimulatedActuator<S>>(
      m, "SimulatedActuator",
      "The simulated lift behind the Actuator interface: read() -> Measurements, write(Command), "
      "advance(dt_control) runs the physics (finer steps) and the sensors.")
      .def(py::init([](const SimConfig& c) {
             throw_if_invalid(c.validate());
             return std::make_unique<SimulatedActuator<S>>(c);
           }),
           py::arg("config") = prototype_sim_config(1), "ValueError when config is invalid.")
      .def("reset", &SimulatedActuator<S>::reset, "Back to t = 0 (same seed).")
      .def(
          "read",
          [](SimulatedActuator<S>& a) {
            Measurements<S> out;
            a.read(out);
            return out;
          },
          "Measurements the controller sees now (sampled, delayed, noisy, stamped).")
      .def(
          "write", [](SimulatedActuator<S>& a, const Command<S>& c) { return a.write(c); },
          py::arg("command"),
          "Applies a Command (non-finite values are replaced by 0 and counted).")
      .def(
          "advance",
          [](SimulatedActuator<S>& a, S dt) {
            check_dt(dt);
            if (dt > 10.0) throw py::value_error("dt = " + std::to_string(dt) + " > 10 s");
            const BusyGuard busy({&a, &a.plant(), &a.plant().patient()},
                                 "SimulatedActuator.advance");
            py::gil_scoped_release release;
            a.advance(dt);
          },
          py::arg("dt"), "Advances by dt [s] (rounded to physics steps), without the GIL.")
      .def("inject_faults", &SimulatedActuator<S>::inject_faults, py::arg("bits"),
           "Raises FaultFlag bits (driver bits disable that driver).")
      .def("clear_faults", &SimulatedActuator<S>::clear_faults, py::arg("bits"), "Clears bits.")
      .def("set_power", &SimulatedActuator<S>::set_power, py::arg("on"),
           "Power on/off (off: drivers and servo unpowered).")
      .def("freeze_sensor", &SimulatedActuator<S>::freeze_sensor, py::arg("sensor"), py::arg("on"),
           "A frozen sensor stops publishing (stale data).")
      .def("nan_sensor", &SimulatedActuator<S>::nan_sensor, py::arg("sensor"), py::arg("on"),
           "The sensor reports NaN.")
      .def_property_readonly("faults", &SimulatedActuator<S>::faults, "FaultFlag bits")
      .def_property_readonly("time", &SimulatedActuator<S>::time, "Simulation time [s]")
      .def_property_readonly("plant", py::overload_cast<>(&SimulatedActuator<S>::plant, py::const_),
                             py::return_value_policy::reference_internal, "True state (Plant)")
      .def_property_readonly(
          "last_command", [](const SimulatedActuator<S>& a) { return a.last_command(); },
          "Last Command written")
      .def_property_readonly(
          "config", [](const SimulatedActuator<S>& a) { return a.config(); }, "SimConfig (a copy)")
      .def("__repr__", [](const SimulatedActuator<S>& a) {
        return "SimulatedActuator(time=" + repr_of(a.time()) + ", x0=" + repr_of(a.plant().x0()) +
               ", tension=" + repr_of(a.plant().strap_tension()) + ")";
      });

  py::class_<Recorder<S>>(m, "Recorder",
                          "Preallocated log of the simulation (fixed columns + extra ones).")
      .def(py::init([](std::size_t capacity, std::size_t extra) {
             if (capacity > (std::size_t{1} << 26)) {
               throw py::value_error("capacity = " + std::to_string(capacity) +
                                     " is outside the valid range [0, 67108864]");
             }
             return Recorder<S>(capacity, extra);
           }),
           py::arg("capacity"), py::arg("extra") = 0, "Rows reserved, extra columns (<= 16).")
      .def(
          "record",
          [](Recorder<S>& r, const SimulatedActuator<S>& a, int mode, const py::handle& extra) {
            if (extra.is_none()) return r.record(a, mode);
            auto e = as_vector(extra, "extra");
            return r.record(a, mode, e.data(), static_cast<std::size_t>(e.shape(0)));
          },
          py::arg("actuator"), py::arg("mode") = 0, py::arg("extra") = py::none(),
          "Appends a row; False when full (counted in `dropped`).")
      .def("clear", &Recorder<S>::clear, "Removes every row.")
      .def_property_readonly("rows", &Recorder<S>::rows, "Rows recorded")
      .def_property_readonly("capacity", &Recorder<S>::capacity, "Rows reserved")
      .def_property_readonly("dropped", &Recorder<S>::dropped, "Rows that did not fit")
      .def_property_readonly("columns", &recorder_columns, "Column names")
      .def("to_dict", &recorder_dict, "Columns as a dict of 1-D numpy arrays (copies).")
      .def(
          "write_csv",
          [](const Recorder<S>& r, const std::string& path) {
            if (!write_csv(r, path)) throw py::value_error("cannot write " + path);
          },
          py::arg("path"), "Writes the log as CSV (%.17g: exact round trip).")
      .def("__len__", &Recorder<S>::rows)
      .def("__repr__", [](const Recorder<S>& r) {
        return "Recorder(rows=" + std::to_string(r.rows()) +
               ", columns=" + std::to_string(r.columns()) + ")";
      });
  m.def(
      "log_columns",
      []() {
        std::vector<std::tuple<std::string, std::string, std::string>> out;
        auto add = [&out](std::size_t, const char* name, const char* unit, const char* doc,
                          const auto&) { out.emplace_back(name, unit, doc); };
        visit_recorder_columns<S>(add);
        visit_runner_columns<S>(add);
        return out;
      },
      "Every column of a scenario run's log (run_scenario, the CLI's CSV), in order, as "
      "(name, unit, meaning) tuples: the recorder's fixed columns, then the runner's "
      "(docs/csv_columns.md). The same lists name and fill the columns.");
}

void bind_scenarios(py::module_& m) {
  py::enum_<PhaseKind>(m, "PhaseKind", "Kind of motion phase.")
      .value("HOLD", PhaseKind::kHold)
      .value("SIT_TO_STAND", PhaseKind::kSitToStand)
      .value("STAND_TO_SIT", PhaseKind::kStandToSit)
      .value("WALK", PhaseKind::kWalk)
      .value("MOVE", PhaseKind::kMove)
      .value("FALL", PhaseKind::kFall);
  StructBinder<Phase> ph(m, "Phase", "One motion phase of a scenario (docs/scenarios.md).");
  ph.fields();
  ph.finish()
      .def("length", &Phase::length, "Duration [s]")
      .def("height_change", &Phase::height_change, "Signed CoM change [m]");
  py::enum_<OperatorAction>(m, "OperatorAction", "Scheduled operator action.")
      .value("ASSIST", OperatorAction::kAssist)
      .value("TRANSFER", OperatorAction::kTransfer)
      .value("MOVE", OperatorAction::kMove)
      .value("STOP", OperatorAction::kStop)
      .value("SET_MASS", OperatorAction::kSetMass)
      .value("RESET", OperatorAction::kReset);
  StructBinder<OperatorEvent>(m, "OperatorEvent", "A scheduled operator action.").fields().finish();
  StructBinder<PatientSpec>(m, "PatientSpec", "The scenario's patient.").fields().finish();
  StructBinder<ControllerSpec>(m, "ControllerSpec", "The scenario's controller settings.")
      .fields()
      .finish();
  StructBinder<SimSpec>(m, "SimSpec", "Rates, length and seed.").fields().finish();

  py::class_<Scenario> scenario(
      m, "Scenario",
      "A scenario as data (the JSON schema of examples/scenarios, docs/scenarios.md). "
      "to_dict()/from_dict() use the file format; load with load_scenario/builtin_scenario.");
  // patient, controller, sim: the sections' list (the same as the JSON file's).
  Scenario::visit_sections([&scenario](const char* name, auto member, const char* doc) {
    scenario.def_readwrite(name, member, doc);
  });
  scenario.def(py::init<>())
      .def_property(
          "name", [](const Scenario& s) { return fixed_text(s.name.data()); },
          [](Scenario& s, const std::string& v) { s.set_name(v.c_str()); }, "Identifier")
      .def_property(
          "description", [](const Scenario& s) { return fixed_text(s.description.data()); },
          [](Scenario& s, const std::string& v) { s.set_description(v.c_str()); }, "Text")
      .def_property(
          "phases",
          [](const Scenario& s) {
            return std::vector<Phase>(s.phases.begin(), s.phases.begin() + s.phase_count);
          },
          [](Scenario& s, const std::vector<Phase>& v) {
            if (v.size() > kScenarioMaxPhases) {
              throw py::value_error("scenario.phase_count = " + std::to_string(v.size()) +
                                    " is outside the valid range [0, 48]");
            }
            s.phase_count = 0;
            for (const Phase& p : v) s.add_phase(p);
          },
          "Motion phases (list of Phase, at most 48; assign a new list to change)")
      .def_property(
          "events",
          [](const Scenario& s) {
            return std::vector<OperatorEvent>(s.events.begin(), s.events.begin() + s.event_count);
          },
          [](Scenario& s, const std::vector<OperatorEvent>& v) {
            if (v.size() > kScenarioMaxEvents) {
              throw py::value_error("scenario.event_count = " + std::to_string(v.size()) +
                                    " is outside the valid range [0, 48]");
            }
            s.event_count = 0;
            for (const OperatorEvent& e : v) s.add_event(e);
          },
          "Operator schedule (list of OperatorEvent, time order, at most 48)")
      .def("phase_start", &Scenario::phase_start, py::arg("i"), "Start time of phase i [s]")
      .def("fall_time", &Scenario::fall_time, "Start of the fall phase [s] (inf: none)")
      .def("to_json", &scenario_to_json, "The scenario file text (every field).")
      .def_static(
          "from_json",
          [](const std::string& text) { return scenario_or_throw(parse_scenario(text, "json")); },
          py::arg("text"), "Parses scenario JSON (ValueError naming the field path).")
      .def("to_dict", &scenario_to_dict, "The scenario file's JSON as a dict.")
      .def_static("from_dict", &scenario_from_dict, py::arg("data"),
                  "Inverse of to_dict (ValueError naming the field path).")
      .def(py::pickle([](const Scenario& s) { return scenario_to_json(s); },
                      [](const std::string& text) {
                        return scenario_or_throw(parse_scenario(text, "pickle"));
                      }))
      .def("__eq__",
           [](const Scenario& a, const py::object& b) {
             return py::isinstance<Scenario>(b) &&
                    scenario_to_json(a) == scenario_to_json(b.cast<Scenario>());
           })
      .def("__copy__", [](const Scenario& s) { return Scenario(s); })
      .def("__deepcopy__", [](const Scenario& s, const py::dict&) { return Scenario(s); })
      .def(
          "validate", [](const Scenario& s) { return validation_list(s.validate()); },
          "Every problem (field path, value, range); empty when valid.")
      .def(
          "check", [](const Scenario& s) { throw_if_invalid(s.validate()); },
          "ValueError listing every problem.")
      .def("__repr__", [](const Scenario& s) {
        return "Scenario(name=" + repr_of(fixed_text(s.name.data())) +
               ", phases=" + std::to_string(s.phase_count) +
               ", events=" + std::to_string(s.event_count) +
               ", duration=" + repr_of(s.sim.duration) + ")";
      });

  m.def(
      "load_scenario",
      [](const std::string& path) { return scenario_or_throw(load_scenario_file(path)); },
      py::arg("path"), "Reads a scenario JSON file (ValueError naming the file and field).");
  m.def(
      "builtin_scenario",
      [](const std::string& name) { return scenario_or_throw(builtin_scenario(name)); },
      py::arg("name"), "An embedded scenario (ValueError listing the names when unknown).");
  m.def("builtin_scenario_names", &builtin_scenario_names, "Names of the embedded scenarios.");
  m.def("builtin_scenario_text", &builtin_scenario_text, py::arg("name"),
        "JSON text of an embedded scenario ('' when unknown).");
  m.def(
      "parse_algorithm",
      [](const std::string& name) {
        ForceAlgorithm a{};
        if (!parse_algorithm(name, a)) {
          throw py::value_error("unknown controller '" + name +
                                "' (open_loop, friction_comp, friction_comp_offset, pid, dob, "
                                "friction_offset_dob, or a..e)");
        }
        return a;
      },
      py::arg("name"), "ForceAlgorithm from its identifier or paper letter.");
  m.def("algorithm_name", &algorithm_name, py::arg("algorithm"),
        "Identifier of a ForceAlgorithm ('dob', ...).");
  m.def(
      "algorithm_label",
      [](ForceAlgorithm a) {
        for (const AlgorithmName& n : kAlgorithmNames) {
          if (n.algorithm == a) return std::string(n.label);
        }
        return std::string("?");
      },
      py::arg("algorithm"), "The paper's label ('e) DOB', ...).");

  StructBinder<TrajectoryBuild>(m, "TrajectoryBuild", "Result of build_trajectory.")
      .fields()
      .finish();
  m.def(
      "build_trajectory",
      [](const Scenario& s) {
        Trajectory t;
        const TrajectoryBuild b = build_trajectory(s, t);
        return py::make_tuple(b, t);
      },
      py::arg("scenario"), "(TrajectoryBuild, Trajectory) of the scenario's phases.");
  m.def(
      "make_sim_config",
      [](const Scenario& s, const SimConfig& base) {
        throw_if_invalid(s.validate());
        SimConfig out;
        if (!make_sim_config(s, base, out)) {
          throw py::value_error("the scenario's phases do not fit into a trajectory");
        }
        return out;
      },
      py::arg("scenario"), py::arg("base") = prototype_sim_config(1),
      "The SimConfig of a scenario (patient, trajectory, rates, seed) on top of `base`.");
}

/// The controller the CLI and the experiments use for scenario `s`: the preset of its
/// algorithm with the compensator and brake calibration identified on the simulated plant.
LiftConfig<S> identified_lift_config(const Scenario& s) {
  py::gil_scoped_release release;
  return lift_config_for(s, prototype_identification());
}

/// Owns a ScenarioRunner (large, non-movable members: heap-allocated once).
struct PyRunner {
  std::unique_ptr<ScenarioRunner<S>> r;
};

/// Marks a runner and every part Python can hold a reference to as busy.
BusyGuard runner_guard(PyRunner& p, const char* what) {
  auto& a = p.r->actuator();
  return BusyGuard(
      {&p, p.r.get(), &a, &a.plant(), &a.plant().patient(), &p.r->recorder(), &p.r->controller()},
      what);
}

py::dict run_log(const ScenarioRunner<S>& r) { return recorder_dict(r.recorder()); }

void bind_runner(py::module_& m) {
  py::class_<PyRunner>(
      m, "ScenarioRunner",
      "Closed loop: SimulatedActuator + LiftController + Recorder, operator schedule from the "
      "scenario. step() runs one control period; run() runs to the end in C++ without the GIL.")
      // Arguments by value: copied under the GIL, so the validated copies are the ones used
      // after the GIL is released (no other thread can change them in between).
      .def(py::init([](const Scenario s, const SimConfig base,
                       const std::optional<LiftConfig<S>> lift_opt) {
             throw_if_invalid(s.validate());
             const LiftConfig<S> lift = lift_opt ? *lift_opt : identified_lift_config(s);
             throw_if_invalid(lift.validate());
             SimConfig sc;
             if (!make_sim_config(s, base, sc)) {
               throw py::value_error("the scenario's phases do not fit into a trajectory");
             }
             throw_if_invalid(sc.validate());
             PyRunner p;
             py::gil_scoped_release release;
             p.r = std::make_unique<ScenarioRunner<S>>(s, sc, lift);
             return p;
           }),
           py::arg("scenario"), py::arg("sim_config") = prototype_sim_config(1),
           py::arg("lift_config") = py::none(),
           "ValueError when the scenario or a configuration is invalid. The scenario sets the "
           "patient, trajectory, rates and seed on top of `sim_config`; lift_config defaults to "
           "lift_config_for(scenario, prototype_identification()).")
      .def(
          "step", [](PyRunner& p) { return p.r->step(); }, "One control period; False at the end.")
      .def(
          "run",
          [](PyRunner& p) {
            const BusyGuard busy = runner_guard(p, "ScenarioRunner.run");
            py::gil_scoped_release release;
            p.r->run();
          },
          "Runs to the end (C++, GIL released).")
      .def_property_readonly(
          "steps", [](const PyRunner& p) { return p.r->steps(); }, "Periods run")
      .def_property_readonly(
          "total_steps", [](const PyRunner& p) { return p.r->total_steps(); }, "Periods in all")
      .def_property_readonly(
          "dt", [](const PyRunner& p) { return p.r->dt(); }, "Control period [s]")
      .def_property_readonly(
          "refusals", [](const PyRunner& p) { return p.r->refusals(); }, "Refused requests")
      .def_property_readonly(
          "status", [](const PyRunner& p) { return p.r->controller().status(); },
          "The controller's LiftStatus")
      .def_property_readonly(
          "time", [](const PyRunner& p) { return p.r->actuator().time(); }, "Sim time [s]")
      .def_property_readonly(
          "plant", [](const PyRunner& p) -> const Plant& { return p.r->actuator().plant(); },
          py::return_value_policy::reference_internal, "True state (Plant)")
      .def(
          "inject_faults",
          [](PyRunner& p, std::uint32_t bits) { p.r->actuator().inject_faults(bits); },
          py::arg("bits"), "Raises FaultFlag bits on the simulated actuator.")
      .def(
          "log",
          [](PyRunner& p) {
            const BusyGuard busy({&p, p.r.get()}, "ScenarioRunner.log");
            return run_log(*p.r);
          },
          "Recorded columns so far: dict name -> 1-D numpy array (copies).")
      .def(
          "write_csv",
          [](const PyRunner& p, const std::string& path) {
            if (!write_csv(p.r->recorder(), path)) throw py::value_error("cannot write " + path);
          },
          py::arg("path"), "Writes the log as CSV.")
      .def("__repr__", [](const PyRunner& p) {
        return "ScenarioRunner(scenario=" + repr_of(fixed_text(p.r->scenario().name.data())) +
               ", steps=" + std::to_string(p.r->steps()) + "/" +
               std::to_string(p.r->total_steps()) + ")";
      });

  m.def(
      "run_scenario",
      [](const Scenario s, const std::optional<LiftConfig<S>> lift,
         const std::optional<SimConfig> sim,
         const std::optional<Robot> robot) {  // copies: validated and used alike
        throw_if_invalid(s.validate());
        LiftConfig<S> lc;
        if (lift) {
          lc = *lift;
        } else if (robot) {  // the robot's controller with its plant's identification
          Identification id;
          {
            py::gil_scoped_release release;  // `robot` is this call's own copy
            id = robot_identification(*robot);
          }
          lc = lift_config_for(s, id, &*robot);
        } else {
          lc = identified_lift_config(s);
        }
        SimConfig base = prototype_sim_config(s.sim.seed);
        if (sim) {
          base = *sim;
        } else if (robot) {  // the robot's true plant with the scenario's noise seed
          base = robot->sim;
          base.seed = s.sim.seed;
        }
        throw_if_invalid(lc.validate());
        SimConfig sc;
        if (!make_sim_config(s, base, sc)) {
          throw py::value_error("the scenario's phases do not fit into a trajectory");
        }
        throw_if_invalid(sc.validate());
        std::unique_ptr<ScenarioRunner<S>> r;
        {
          py::gil_scoped_release release;
          r = std::make_unique<ScenarioRunner<S>>(s, sc, lc);
          r->run();
        }
        return run_log(*r);
      },
      py::arg("scenario"), py::arg("lift_config") = py::none(), py::arg("sim_config") = py::none(),
      py::arg("robot") = py::none(),
      "Runs a whole scenario closed-loop in C++ (GIL released).\n\n"
      "Parameters\n----------\nscenario : Scenario\nlift_config : LiftConfig, optional\n"
      "    Default: lift_config_for(scenario, robot_identification(robot), robot=robot), the\n"
      "    preset of the scenario's algorithm and fall settings with the compensator and brake\n"
      "    calibration identified on the simulated plant (what run_trial and the CLI use).\n"
      "sim_config : SimConfig, optional\n    Default: the robot's sim with the scenario's seed\n"
      "    (prototype_sim_config(scenario.sim.seed) for the prototype).\n"
      "robot : Robot, optional\n    The robot both defaults come from (load_robot(path));\n"
      "    default: the prototype.\n\n"
      "Returns\n-------\ndict of str -> numpy.ndarray\n    Every recorded column (time [s], x0 "
      "[m], v0 [m/s], force_measured [N], mode, ...), one row per control period.");
}

void bind_identification(py::module_& m) {
  StructBinder<FrictionSweepOptions>(m, "FrictionSweepOptions", "Friction measurement settings.")
      .fields()
      .finish();
  StructBinder<FrictionPoint>(m, "FrictionPoint", "One steady-state friction point.")
      .fields()
      .finish();
  StructBinder<FrictionIdentification>(m, "FrictionIdentification", "Friction sweep + fit.")
      .fields()
      .finish();
  StructBinder<BrakeSweepOptions>(m, "BrakeSweepOptions", "Brake calibration settings.")
      .fields()
      .finish();
  StructBinder<BrakePoint>(m, "BrakePoint", "One angle of the brake calibration.")
      .fields()
      .finish();
  StructBinder<BrakeIdentification>(m, "BrakeIdentification", "Brake sweep + line fit.")
      .fields()
      .finish();
  StructBinder<Identification>(m, "Identification", "Friction and brake identification.")
      .fields()
      .finish();

  m.def(
      "identify_friction",
      [](const SimConfig c, const FrictionSweepOptions o) {  // copies (GIL released below)
        throw_if_invalid(c.validate());
        py::gil_scoped_release release;
        return identify_friction(c, o);
      },
      py::arg("config") = prototype_sim_config(1), py::arg("options") = FrictionSweepOptions{},
      "Speed sweep at constant loads on the simulated lift + tanh fit (GIL released).");
  m.def(
      "identify_brake",
      [](const SimConfig c, const BrakeSweepOptions o) {  // copies (GIL released below)
        throw_if_invalid(c.validate());
        py::gil_scoped_release release;
        return identify_brake(c, o);
      },
      py::arg("config") = prototype_sim_config(1), py::arg("options") = BrakeSweepOptions{},
      "Servo-angle sweep with the anchored strap + line fit (GIL released).");
  m.def(
      "prototype_identification",
      []() {
        py::gil_scoped_release release;
        return prototype_identification();
      },
      "The prototype's identification with default options (computed once per process).");
  m.def(
      "robot_identification",
      [](const Robot r) {  // a copy (GIL released below)
        py::gil_scoped_release release;
        return robot_identification(r);
      },
      py::arg("robot"),
      "The identification of `robot`'s simulated plant (friction and brake sweeps, the CLI's "
      "and campaign's): the cached prototype_identification() for the prototype's mechanics, "
      "a few seconds of sweeps for another robot (GIL released).");
}

const Identification& identification_or_default(const Identification* id) {
  if (id == nullptr) {
    py::gil_scoped_release release;
    return prototype_identification();
  }
  return *id;
}

/// `id`, or the identification of `robot`'s plant (the cached prototype one for the prototype
/// or no robot): a copy, made under the GIL.
Identification identification_for(const Identification* id, const std::optional<Robot>& robot) {
  if (id != nullptr || !robot) return identification_or_default(id);
  const Robot r = *robot;
  py::gil_scoped_release release;
  return robot_identification(r);
}

void bind_experiments(py::module_& m) {
  StructBinder<AssistanceStats>(m, "AssistanceStats", "Force tracking during assistance.")
      .fields()
      .finish();
  StructBinder<FallStats>(m, "FallStats", "Fall arrest measured as in the paper.")
      .fields()
      .finish();
  StructBinder<TrialResult>(m, "TrialResult", "Summary of one scenario run.").fields().finish();
  StructBinder<Participant>(m, "Participant", "A simulated participant.").fields().finish();
  StructBinder<FidelityRow>(m, "FidelityRow", "One controller of the fidelity table.")
      .fields()
      .finish();
  StructBinder<FallRow>(m, "FallRow", "One row of the fall table.").fields().finish();

  m.def(
      "lift_config_for",
      [](const Scenario& s, const Identification* id, const std::optional<Robot>& robot) {
        const Identification ident = identification_for(id, robot);
        return lift_config_for(s, ident, robot ? &*robot : nullptr);
      },
      py::arg("scenario"), py::arg("identification") = nullptr, py::arg("robot") = py::none(),
      "LiftConfig for a scenario with the identified compensator and brake calibration, on "
      "`robot` (a Robot, e.g. load_robot(path); default: the prototype). The identification "
      "defaults to the robot's own (identify its simulated plant).");
  m.def(
      "run_trial",
      [](const Scenario s, const Identification* id, double split_speed, const std::string& csv,
         const std::optional<Robot> robot) {
        throw_if_invalid(s.validate());
        const Identification ident = identification_for(id, robot);  // a copy (GIL released)
        TrialOptions o;
        o.split_speed = split_speed;
        o.csv_path = csv;
        o.robot = robot ? &*robot : nullptr;
        py::gil_scoped_release release;
        return run_trial(s, ident, o);
      },
      py::arg("scenario"), py::arg("identification") = nullptr, py::arg("split_speed") = 0.3,
      py::arg("csv_path") = "", py::arg("robot") = py::none(),
      "Runs a scenario with the identified controller (as the CLI's `trial`, `robot` as its "
      "--robot; default: the prototype), GIL released.\n\n"
      "Returns\n-------\nTrialResult\n    Per-phase summary; the log goes to csv_path if given.");
  m.def("make_participants", &make_participants, py::arg("n"), py::arg("seed") = 2024,
        "n participants, masses spread over 45-100 kg.");
  m.def("participant_course", &participant_course, py::arg("course"), py::arg("participant"),
        "The get-up-and-go course for a participant.");
  m.def(
      "run_fidelity",
      [](const Identification* id, int participants, double unloading, double walk_distance,
         const std::vector<ForceAlgorithm>& algorithms, const std::string& csv_dir,
         const std::optional<Robot> robot) {
        if (participants < 1 || participants > 1000) {
          throw py::value_error("participants = " + std::to_string(participants) +
                                " is outside the valid range [1, 1000]");
        }
        const Identification ident = identification_for(id, robot);  // a copy (GIL released)
        FidelityOptions o;
        o.robot = robot ? &*robot : nullptr;
        o.participants = participants;
        o.unloading = unloading;
        o.walk_distance = walk_distance;
        if (!algorithms.empty()) o.algorithms = algorithms;
        o.csv_dir = csv_dir;
        py::gil_scoped_release release;
        return run_fidelity(ident, o);
      },
      py::arg("identification") = nullptr, py::arg("participants") = 8,
      py::arg("unloading") = 200.0, py::arg("walk_distance") = 4.0,
      py::arg("algorithms") = std::vector<ForceAlgorithm>{}, py::arg("csv_dir") = "",
      py::arg("robot") = py::none(),
      "The force-fidelity table (paper Table Force_algo_results), GIL released.\n\n"
      "Returns\n-------\nlist of FidelityRow\n    MAE [N] standing/sitting (|v0| >= 0.3 m/s) and "
      "walking, with the paper's values.");
  m.def(
      "run_fall_table",
      [](const Identification* id, const std::vector<double>& masses, const std::string& csv_dir,
         const std::optional<Robot> robot) {
        const Identification ident = identification_for(id, robot);  // a copy (GIL released)
        FallOptions o;
        o.robot = robot ? &*robot : nullptr;
        if (!masses.empty()) o.masses = masses;
        o.csv_dir = csv_dir;
        py::gil_scoped_release release;
        return run_fall_table(ident, o);
      },
      py::arg("identification") = nullptr, py::arg("masses") = std::vector<double>{},
      py::arg("csv_dir") = "", py::arg("robot") = py::none(),
      "The fall table (paper Table fall): each mass at max force, 2 and 1 m/s^2, GIL released.");
}

}  // namespace

namespace {

void bind_robot(py::module_& m) {
  py::class_<Robot> robot_cls(m, "Robot",
                              "A robot description (robots/*.json, docs/robots.md): what its "
                              "controller is told (lift: LiftConfig) and what the simulated "
                              "plant really is (sim: SimConfig). Load one with load_robot(path).");
  Robot::visit_fields([&](const char* name, auto member, const char*, const char* doc) {
    robot_cls.def_readwrite(name, member, doc);
  });
  robot_cls.def(py::init<>(), "The paper's prototype.")
      .def("to_json", &robot_to_json,
           "The robot file's JSON text (every field; load_robot/from_json read it back "
           "bit-identical).")
      .def_static(
          "from_json",
          [](const std::string& text, const std::string& origin, bool allow_unstamped) {
            RobotLoad l =
                parse_robot(text, origin, true,
                            allow_unstamped ? ChecksumRule::kAllowMissing : ChecksumRule::kRequire);
            if (!l.ok) throw py::value_error(l.error);
            if (!l.warning.empty() && PyErr_WarnEx(PyExc_UserWarning, l.warning.c_str(), 1) != 0)
              throw py::error_already_set();
            return l.robot;
          },
          py::arg("text"), py::arg("origin") = "<string>", py::arg("allow_unstamped") = false,
          "Parses robot JSON text (ValueError naming the JSON path and the valid range, or a "
          "checksum that is missing or differs from the lift config's; allow_unstamped=True "
          "accepts a missing one with a UserWarning).")
      .def(
          "save",
          [](const Robot& r, const std::string& path) {
            std::string err;
            if (!save_robot_file(r, path, err)) throw py::value_error(err);
          },
          py::arg("path"), "Writes the robot file.")
      .def(
          "__eq__",
          [](const Robot& a, const py::object& b) {
            return py::isinstance<Robot>(b) && same_robot(a, b.cast<const Robot&>());
          },
          "Every field identical (doubles bit for bit).")
      .def("__repr__", [](const Robot& r) { return "Robot(name=" + repr_of(r.name) + ")"; });
  m.def(
      "load_robot",
      [](const std::string& path, bool allow_unstamped) {
        RobotLoad l = load_robot_file(
            path, allow_unstamped ? ChecksumRule::kAllowMissing : ChecksumRule::kRequire);
        if (!l.ok) throw py::value_error(l.error);
        if (!l.warning.empty() && PyErr_WarnEx(PyExc_UserWarning, l.warning.c_str(), 1) != 0)
          throw py::error_already_set();
        return l.robot;
      },
      py::arg("path"), py::arg("allow_unstamped") = false,
      "Loads a robot description file (JSON). ValueError naming the JSON path and the valid "
      "range on unknown or duplicate keys, wrong types, out-of-range numbers, an invalid "
      "configuration, or a checksum that differs from the lift config's CRC-32 (re-stamp "
      "after an intentional edit: dualmotor robot --stamp FILE) or is missing "
      "(allow_unstamped=True accepts that with a UserWarning).");
  m.def(
      "robot_checksum", [](const Robot& r) { return robot_checksum(r); }, py::arg("robot"),
      "The CRC-32 a robot file carries: config_checksum() of robot.lift (the lift config as "
      "the firmware stores it, as floats).");
  m.def("prototype_robot", &prototype_robot,
        "The paper's prototype: LiftConfig.prototype() and prototype_sim_config().");
}

}  // namespace

void bind_sim(py::module_& m) {
  bind_config(m);
  bind_robot(m);
  bind_actuator_sim(m);
  bind_scenarios(m);
  bind_runner(m);
  bind_identification(m);
  bind_experiments(m);
}

}  // namespace dualmotor::py_bindings
