# SPDX-License-Identifier: MIT
"""Hostile use of the bound objects (issue 13, "Bad input"): objects created with __new__ and
never initialised, objects shared by threads while a call runs without the GIL, configurations
changed by another thread while a run uses them, and enumeration values outside their set.
Each property is checked class-wide: every class of the extension, every enumeration."""
import inspect
import pickle
import sys
import threading

import pytest

import dualmotor as dm
from dualmotor import _dualmotor

CLASSES = [c for _, c in inspect.getmembers(_dualmotor, inspect.isclass)
           if c.__module__ == _dualmotor.__name__]
ENUMS = [c for c in CLASSES if hasattr(c, "__members__")]
STRUCTS = [c for c in CLASSES if hasattr(c, "to_dict") and hasattr(c, "from_dict")]
UNINIT = "never initialised"


def _members(cls):
    """(name, kind) of every public member and the dunders that read the object."""
    out = []
    for name, d in cls.__dict__.items():
        if name in ("__init__", "__setstate__", "__new__", "__doc__", "__module__",
                    "__members__", "__hash__", "__dict__", "__weakref__") or \
                (name.startswith("_") and not name.startswith("__")):
            continue
        if isinstance(d, property):
            out.append((name, "property"))
        elif isinstance(d, staticmethod) or isinstance(d, classmethod):
            continue
        elif callable(d):
            out.append((name, "method"))
    return out


def test_the_module_has_the_classes_this_test_iterates():
    assert len(CLASSES) > 80 and len(ENUMS) > 15 and len(STRUCTS) > 60
    assert dm.LiftStatus in STRUCTS and dm.Mode in ENUMS and dm.ScenarioRunner in CLASSES


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_member_of_an_uninitialised_object_raises(cls):
    obj = cls.__new__(cls)
    members = _members(cls)
    for name, kind in members:
        with pytest.raises(TypeError, match=UNINIT):
            if kind == "property":
                getattr(obj, name)
            else:
                getattr(obj, name)()
    if "__repr__" in cls.__dict__:
        with pytest.raises(TypeError, match=UNINIT):
            repr(obj)
    for name, kind in members:  # setters too
        d = cls.__dict__[name]
        if kind == "property" and d.fset is not None:
            with pytest.raises(TypeError, match=UNINIT):
                setattr(obj, name, 0)


@pytest.mark.parametrize("cls", [c for c in STRUCTS if c not in ENUMS],
                         ids=lambda c: c.__name__)
def test_uninitialised_objects_are_refused_as_arguments_and_pickle(cls):
    obj = cls.__new__(cls)
    with pytest.raises(TypeError, match=UNINIT):
        pickle.dumps(obj)
    with pytest.raises(TypeError, match=UNINIT):
        cls() == obj  # noqa: B015 (the comparison reads `obj`)
    if cls is dm.Scenario:
        return  # a default Scenario (no name, no phases) is not a valid scenario to pickle
    good = cls()  # every struct has a keyword constructor with defaults
    again = pickle.loads(pickle.dumps(good))  # pickling (__new__ + __setstate__) works
    assert repr(again) == repr(good)  # (repr: NaN defaults compare equal)


def test_uninitialised_arguments_of_functions_constructors_and_setters():
    cfg = dm.LiftConfig.__new__(dm.LiftConfig)
    with pytest.raises(TypeError, match="LiftConfig.*" + UNINIT):
        dm.LiftController(cfg)
    with pytest.raises(TypeError, match=UNINIT):
        dm.LiftConfig.for_actuator(dm.ActuatorParams.__new__(dm.ActuatorParams))
    with pytest.raises(TypeError, match=UNINIT):
        dm.capabilities(dm.ActuatorParams.__new__(dm.ActuatorParams))
    ok = dm.LiftConfig.prototype()
    with pytest.raises(TypeError, match=UNINIT):
        ok.actuator = dm.ActuatorParams.__new__(dm.ActuatorParams)
    assert ok == dm.LiftConfig.prototype()  # the refused write changed nothing
    ident = dm.FrictionIdentification()
    with pytest.raises(TypeError, match=UNINIT):  # inside a list
        ident.points = [dm.FrictionPoint(), dm.FrictionPoint.__new__(dm.FrictionPoint)]
    with pytest.raises(TypeError, match=UNINIT):  # as a keyword argument
        dm.LiftController(config=cfg)
    with pytest.raises(TypeError, match=UNINIT):  # a pointer argument is not silently None
        dm.run_trial(dm.builtin_scenario("complete_trial"),
                     dm.Identification.__new__(dm.Identification))


def test_initialising_later_makes_the_object_usable():
    obj = dm.PidConfig.__new__(dm.PidConfig)
    obj.__init__(kp=2.0)
    assert obj.kp == 2.0 and obj == dm.PidConfig(kp=2.0)


# ---- threads ------------------------------------------------------------------------------------

def _short_scenario(duration=6.0):
    s = dm.builtin_scenario("sit_to_stand")  # 6 s: assistance, a sit-to-stand
    assert s.sim.duration == duration
    return s


def _reference_log(duration):
    r = dm.ScenarioRunner(_short_scenario(duration))
    r.run()
    return r.log()


def _same_logs(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].tobytes() == b[k].tobytes(), k


def _run_in_thread(fn):
    done = threading.Event()
    errors = []

    def body():
        try:
            fn()
        except BaseException as e:  # noqa: BLE001 (reported to the test thread)
            errors.append(e)
        finally:
            done.set()
    t = threading.Thread(target=body)
    t.start()
    return t, done, errors


def test_a_runner_used_from_two_threads_refuses_the_second_use():
    ref = _reference_log(6.0)
    refused = []
    for _attempt in range(5):  # the other thread must be inside run(): retried until it was
        runner = dm.ScenarioRunner(_short_scenario(6.0))
        t, done, errors = _run_in_thread(runner.run)
        while not done.is_set():
            for use in (lambda: runner.steps, runner.step, runner.run, runner.log,
                        lambda: runner.status, lambda: runner.plant.energy):
                try:
                    use()
                except RuntimeError as e:
                    refused.append(str(e))
        t.join()
        assert not errors, errors
        if refused:
            break
    assert refused, "run() never overlapped with the main thread in 5 attempts"
    assert all("in use by another thread" in m for m in refused), refused[:3]
    # The refusals changed nothing: the run is the single-threaded run, bit for bit.
    assert runner.steps == runner.total_steps
    _same_logs(runner.log(), ref)


def test_a_simulated_actuator_advancing_without_the_gil_refuses_other_threads():
    act = dm.SimulatedActuator(dm.prototype_sim_config(1))
    refused = []
    for _attempt in range(5):
        t, done, errors = _run_in_thread(lambda: act.advance(2.0))
        while not done.is_set():
            try:
                act.write(dm.Command())
            except RuntimeError as e:
                refused.append(str(e))
        t.join()
        assert not errors, errors
        if refused:
            break
    assert refused and "SimulatedActuator" in refused[0] and "another thread" in refused[0]


def test_a_configuration_changed_by_another_thread_during_a_run_is_not_seen():
    """Validation and use read the same copy: a run started with a configuration and a scenario
    gives the result of those, whatever another thread writes into them meanwhile."""
    scenario = _short_scenario(6.0)
    cfg = dm.lift_config_for(scenario)
    sim = dm.prototype_sim_config(scenario.sim.seed)
    ref = dm.run_scenario(scenario, lift_config=cfg, sim_config=sim)
    out = {}
    started = threading.Event()

    def worker():
        started.set()  # the call below converts (copies) its arguments before the GIL can move
        out.update(dm.run_scenario(scenario, lift_config=cfg, sim_config=sim))
    old = sys.getswitchinterval()
    sys.setswitchinterval(0.05)  # no forced switch between set() and the call's conversion
    try:
        t, done, errors = _run_in_thread(worker)
        started.wait()
        k = 0
        while not done.is_set():  # invalid and absurd values, as fast as the GIL allows
            k += 1
            cfg.actuator.r = -1.0 if k % 2 else 1e308
            cfg.transfer_speed = float("nan")
            sim.plant.patient.g = -5.0
            scenario.patient.mass = 1e9
            scenario.sim.duration = 0.5 + 0.01 * k
        t.join()
    finally:
        sys.setswitchinterval(old)
    assert not errors, errors
    assert k > 0
    _same_logs(out, ref)


# ---- enumerations --------------------------------------------------------------------------------

@pytest.mark.parametrize("cls", ENUMS, ids=lambda c: c.__name__)
def test_enumeration_values_outside_their_set_are_refused(cls):
    values = sorted({int(v) for v in cls.__members__.values()})
    for v in values:  # every declared value is accepted and keeps its name
        assert cls(v).name in cls.__members__
    flags = cls.__name__.endswith("Flag")
    allbits = 0
    for v in values:
        allbits |= v
    bad = [-1, 99, 1 << 40]
    if flags:
        bad = [-1, (allbits << 1) & ~allbits, 1 << 40]
        combo = values[1] | values[-1]
        assert int(cls(combo)) == combo
    else:
        bad += [max(values) + 1]
        bad += [v for v in range(min(values), max(values)) if v not in values]
    for v in bad:
        with pytest.raises(ValueError, match=cls.__name__):
            cls(v)
    with pytest.raises(TypeError):
        cls(1.5)
    crafted = cls.__new__(cls)  # a pickle carrying an out-of-range value
    with pytest.raises(ValueError, match=cls.__name__):
        crafted.__setstate__(bad[1])
    m = cls(values[-1])
    assert pickle.loads(pickle.dumps(m)) == m


def test_ints_where_an_enumeration_is_expected_are_refused():
    cfg = dm.LiftConfig.prototype()
    with pytest.raises(TypeError):
        cfg.algorithm = 3
    with pytest.raises(TypeError):
        dm.LiftConfig.prototype(2)
    with pytest.raises(TypeError):
        dm.OperatorInput(request=99)
    with pytest.raises(TypeError):
        dm.LiftConfig.from_dict({"algorithm": 1})
    with pytest.raises(ValueError, match="unknown value 'KALMAN'"):
        dm.LiftConfig.from_dict({"algorithm": "KALMAN"})
    assert cfg == dm.LiftConfig.prototype()
    ctrl = dm.LiftController(cfg)
    with pytest.raises(ValueError, match="Request"):
        dm.OperatorInput(request=dm.Request(42))
    assert ctrl.status.mode == dm.Mode.TRANSFER
