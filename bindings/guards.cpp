// SPDX-License-Identifier: MIT
// Class-wide guards against hostile use of the bound objects (issue 13, "Bad input"):
// - an object created with `cls.__new__(cls)` and never initialised is refused by every bound
//   function and method (TypeError naming the class), never read;
// - an object that a call is using without the GIL (BusyGuard in common.hpp) is refused by any
//   other call that receives it (RuntimeError), so two threads never share it;
// - an enumeration value outside its declared set (Mode(99), a crafted pickle) is refused
//   (ValueError listing the valid values); flag enumerations accept combinations of their bits.
// The guards wrap the module's functions at import time; the wrapped functions keep their
// names and docstrings (the stubs are generated from them).
#include <pybind11/eval.h>

#include <string>

#include "common.hpp"

namespace dualmotor::py_bindings {

namespace {

// Checks one argument (recursing into lists, tuples and dict values); `where` names the call.
void check_object(const py::handle& obj, const std::string& where, int depth) {
  PyObject* o = obj.ptr();
  if (o == nullptr || depth > 4) return;
  if (PyList_Check(o) || PyTuple_Check(o)) {
    for (const py::handle item : obj) check_object(item, where, depth + 1);
    return;
  }
  if (PyDict_Check(o)) {
    for (const auto item : py::reinterpret_borrow<py::dict>(obj)) {
      check_object(item.second, where, depth + 1);
    }
    return;
  }
  if (py::detail::get_type_info(Py_TYPE(o)) == nullptr) return;  // not a bound C++ type
  auto* inst = reinterpret_cast<py::detail::instance*>(o);
  for (auto vh : py::detail::values_and_holders(inst)) {
    const std::string type = py::str(py::type::handle_of(obj).attr("__name__"));
    if (!vh.instance_registered() || vh.value_ptr() == nullptr) {
      throw py::type_error(where + ": this " + type +
                           " object was never initialised (created with " + type +
                           ".__new__ without __init__); construct it with " + type + "(...)");
    }
    if (busy_objects().count(vh.value_ptr()) != 0) {
      throw std::runtime_error(where + ": this " + type +
                               " object is in use by another thread (a call that released the "
                               "GIL is still running on it); use one object per thread");
    }
  }
}

// The wrapping, in Python: it needs the functions' descriptors (instance methods, properties,
// static methods) exactly as pybind11 put them in the classes' dictionaries.
const char* const kInstall = R"PY(
import functools

def _install(mod, check):
    instancemethod = type(mod.Pid.__dict__["reset"])
    never = {"__new__", "__init_subclass__", "__subclasshook__", "__class_getitem__"}

    def wrap(f, where, skip_self):
        @functools.wraps(f)
        def guarded(*args, **kwargs):
            check(args[1:] if skip_self else args, kwargs, where)
            return f(*args, **kwargs)
        return guarded

    def enum_init(cls, f):
        values = sorted({int(v) for v in cls.__members__.values()})
        flags = cls.__name__.endswith("Flag")  # FaultFlag, SaturationFlag: bit sets
        allbits = 0
        for v in values:
            allbits |= v
        names = ", ".join("%d %s" % (int(v), n) for n, v in cls.__members__.items())

        def valid(v):
            return (v & ~allbits) == 0 and v >= 0 if flags else v in values

        @functools.wraps(f)
        def init(self, value, *args, **kwargs):
            if not isinstance(value, int) or isinstance(value, bool):
                raise TypeError("%s(%r): the value must be an int or a %s" %
                                (cls.__name__, value, cls.__name__))
            if not valid(int(value)):
                raise ValueError("%s(%d) is outside the declared values (%s)%s" %
                                 (cls.__name__, value, names,
                                  "; combinations of these bits are allowed" if flags else ""))
            return f(self, value, *args, **kwargs)
        return init

    for name in dir(mod):
        obj = getattr(mod, name)
        if isinstance(obj, type) and obj.__module__ == mod.__name__:
            cls = obj
            is_enum = hasattr(cls, "__members__")
            for attr, d in list(cls.__dict__.items()):
                where = "%s.%s" % (cls.__name__, attr)
                if attr in never:
                    continue
                if isinstance(d, instancemethod):
                    f = d.__func__
                    if attr in ("__init__", "__setstate__"):
                        g = enum_init(cls, f) if is_enum else f
                        g = wrap(g, where, True)
                    else:
                        g = wrap(f, where, False)
                    setattr(cls, attr, g)
                elif type(d) is property:
                    fget = wrap(d.fget, where, False) if d.fget else None
                    fset = wrap(d.fset, where, False) if d.fset else None
                    setattr(cls, attr, property(fget, fset, d.fdel, d.__doc__))
                elif isinstance(d, staticmethod):
                    setattr(cls, attr, staticmethod(wrap(d.__func__, where, False)))
        elif callable(obj) and type(obj).__name__ == "builtin_function_or_method" \
                and not name.startswith("_"):
            setattr(mod, name, wrap(obj, name, False))
)PY";

}  // namespace

void install_object_guards(py::module_& m) {
  auto check = [](const py::tuple& args, const py::dict& kwargs, const std::string& where) {
    for (const py::handle a : args) check_object(a, where, 0);
    for (const auto item : kwargs) check_object(item.second, where, 0);
  };
  m.def("_check_objects", check, py::arg("args"), py::arg("kwargs"), py::arg("where"),
        "Raises when an argument is a bound object never initialised or busy in another thread.");
  py::dict scope;
  scope["__builtins__"] = py::module_::import("builtins");
  py::exec(py::str(kInstall), scope);
  scope["_install"](m, m.attr("_check_objects"));
}

}  // namespace dualmotor::py_bindings
