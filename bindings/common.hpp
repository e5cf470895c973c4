// SPDX-License-Identifier: MIT
#pragma once
// Shared helpers for the binding modules: Validation -> ValueError, and a binder that gives a
// plain parameter struct keyword construction, repr, equality, dict round trips and pickling.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <deque>

#include <dualmotor/core/fields.hpp>
#include <dualmotor/core/validation.hpp>

namespace dualmotor::py_bindings {

namespace py = pybind11;

/// Every issue of `v` as one message per line.
inline std::string validation_message(const Validation& v) {
  const int n = v.format(nullptr, 0);
  std::string s(static_cast<std::size_t>(n > 0 ? n : 0) + 1, '\0');
  v.format(s.data(), s.size());
  s.resize(static_cast<std::size_t>(n > 0 ? n : 0));
  if (v.dropped() > 0) s += "\n(" + std::to_string(v.dropped()) + " more)";
  return s;
}

/// Raises ValueError with every message when `v` is not ok.
inline void throw_if_invalid(const Validation& v) {
  if (!v.ok()) throw py::value_error(validation_message(v));
}

/// Every issue of `v` as a list of messages (empty when valid).
inline std::vector<std::string> validation_list(const Validation& v) {
  std::vector<std::string> out;
  char buf[512];
  for (const Issue& i : v) {
    i.format(buf, sizeof buf);
    out.emplace_back(buf);
  }
  if (v.dropped() > 0) out.emplace_back("(" + std::to_string(v.dropped()) + " more)");
  return out;
}

/// Adds `validate() -> list[str]` and `check()` (ValueError) to a bound config class, given a
/// function `Validation fn(const T&)`.
template <typename T, typename Fn>
void def_validation(py::class_<T>& cls, Fn fn) {
  cls.def(
      "validate", [fn](const T& self) { return validation_list(fn(self)); },
      "Every problem as a message naming the field, its value and the valid range (empty list "
      "when valid).");
  cls.def(
      "check", [fn](const T& self) { throw_if_invalid(fn(self)); },
      "Raises ValueError listing every problem (field, value, valid range) when invalid.");
}

/// A one-dimensional C-contiguous double array from `obj` (TypeError when not convertible,
/// ValueError naming `what` when not 1-D).
inline py::array_t<double, py::array::c_style | py::array::forcecast> as_vector(
    const py::handle& obj, const char* what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) {
    throw py::type_error(std::string(what) + " must be a sequence of numbers");
  }
  if (a.ndim() != 1) {
    throw py::value_error(std::string(what) + " must be one-dimensional, got " +
                          std::to_string(a.ndim()) + " dimensions");
  }
  return a;
}

/// repr() of a Python object or of a C++ value converted to Python.
template <typename V>
std::string repr_of(const V& value) {
  return py::repr(py::cast(value)).template cast<std::string>();
}

/// A new 1-D double array of length n.
inline py::array_t<double> new_vector(std::size_t n) {
  return py::array_t<double>(static_cast<py::ssize_t>(n));
}

/// Checks that a time step is finite and > 0 (ValueError naming the argument).
inline void check_dt(double dt, const char* name = "dt") {
  if (!(std::isfinite(dt) && dt > 0.0)) {
    throw py::value_error(std::string(name) + " = " + std::to_string(dt) +
                          " is outside the valid range (0, inf)");
  }
}

/// The member type of a data member pointer `M C::*`.
template <typename P>
struct member_type;
/// The member type of a data member pointer `M C::*`.
template <typename M, typename C>
struct member_type<M C::*> {
  using type = M;  ///< M
};
/// `member_type<P>::type`.
template <typename P>
using member_type_t = typename member_type<P>::type;

/// True for `std::vector<E>` where E has a field list.
template <typename M>
struct is_vector_of_fields : std::false_type {};
/// True for `std::vector<E>` where E has a field list.
template <typename E, typename A>
struct is_vector_of_fields<std::vector<E, A>> : std::bool_constant<has_fields_v<E>> {};

/// "doc [unit]", the docstring of a field-list entry; it lives as long as the module (pybind11
/// keeps the pointer).
inline const char* field_docstring(const char* doc, const char* unit) {
  static std::deque<std::string> store;
  store.push_back(std::string(doc) + " [" + unit + "]");
  return store.back().c_str();
}

/// Binds every entry of T's field list (dualmotor/core/fields.hpp) as a read-only attribute of
/// `cls` (docstring "doc [unit]"), in its order, and adds `to_dict()` (enums by name) and, when
/// `repr` is true, a `__repr__` listing every field. For computed results that Python reads but
/// does not build (Capabilities, Kinematics, Transition).
template <typename T>
py::class_<T>& readonly_fields(py::class_<T>& cls, bool repr = true) {
  auto names = std::make_shared<std::vector<std::string>>();
  T::visit_fields([&](const char* name, auto member, const char* unit, const char* doc) {
    cls.def_readonly(name, member, field_docstring(doc, unit));
    names->emplace_back(name);
  });
  auto plain = [](const py::object& v) -> py::object {
    if (py::hasattr(v, "name") && py::hasattr(v.get_type(), "__members__")) return v.attr("name");
    return v;
  };
  cls.def(
      "to_dict",
      [names, plain](const py::object& self) {
        py::dict d;
        for (const auto& f : *names) d[f.c_str()] = plain(self.attr(f.c_str()));
        return d;
      },
      "The fields as a dict of plain Python values (enums by name).");
  if (repr) {
    const std::string cname = py::str(cls.attr("__name__"));
    cls.def("__repr__", [names, cname](const py::object& self) {
      std::string s = cname + "(";
      for (std::size_t i = 0; i < names->size(); ++i) {
        const std::string& f = (*names)[i];
        s += (i == 0 ? "" : ", ") + f + "=" + py::repr(self.attr(f.c_str())).cast<std::string>();
      }
      return s + ")";
    });
  }
  return cls;
}

/// Binds a plain struct T: fields with docs, keyword constructor (unknown names raise
/// TypeError), __repr__, __eq__, to_dict/from_dict (nested structs become nested dicts),
/// pickling through the dict.
template <typename T>
class StructBinder {
 public:
  StructBinder(py::handle scope, const char* name, const char* doc)
      : cls_(scope, name, doc), name_(name) {}

  template <typename M>
  StructBinder& field(const char* name, M T::*member, const char* doc) {
    cls_.def_readwrite(name, member, doc);
    fields_->push_back(name);
    return *this;
  }

  /// Every entry of T's field list (dualmotor/core/fields.hpp) as a field, in its order; the
  /// docstring is the list's doc followed by its unit, e.g. "drum radius [m]".
  /// A `std::vector<E>` member whose E has a field list becomes a list of bound E (dicts in
  /// to_dict/from_dict).
  StructBinder& fields() {
    T::visit_fields([this](const char* name, auto member, const char* unit, const char* doc) {
      using M = member_type_t<decltype(member)>;
      if constexpr (is_vector_of_fields<M>::value) {
        list_field(name, member, field_doc(doc, unit));
      } else {
        field(name, member, field_doc(doc, unit));
      }
    });
    return *this;
  }

  /// A field exposed through getter/setter functions (e.g. text or fixed arrays).
  template <typename Get, typename Set>
  StructBinder& property(const char* name, Get get, Set set, const char* doc) {
    cls_.def_property(name, get, set, doc);
    fields_->push_back(name);
    return *this;
  }

  /// A std::vector<E> field whose elements are bound structs (dicts in to_dict/from_dict).
  template <typename E>
  StructBinder& list_field(const char* name, std::vector<E> T::*member, const char* doc) {
    cls_.def_readwrite(name, member, doc);
    fields_->push_back(name);
    (*element_types_)[name] = [](const py::handle& d) -> py::object {
      return py::type::of<E>().attr("from_dict")(d);
    };
    return *this;
  }

  py::class_<T>& cls() { return cls_; }

  py::class_<T>& finish() {
    auto fields = fields_;
    auto elems = element_types_;
    const std::string cname = name_;
    cls_.def(py::init([fields, elems](const py::kwargs& kw) {
               T value{};
               py::object self = py::cast(value);
               apply(self, kw, *fields, *elems);
               return self.cast<T>();
             }),
             "Keyword construction; omitted fields keep their defaults.");
    cls_.def(
        "to_dict", [fields](const py::object& self) { return to_dict(self, *fields); },
        "The fields as a (nested) dict of plain Python values.");
    cls_.def_static(
        "from_dict",
        [fields, elems](const py::dict& d) {
          T value{};
          py::object self = py::cast(value);
          apply(self, d, *fields, *elems);
          return self.cast<T>();
        },
        py::arg("data"),
        "Builds an instance from a dict made by to_dict (unknown keys: TypeError).");
    cls_.def("__repr__", [fields, cname](const py::object& self) {
      std::string s = cname + "(";
      bool first = true;
      for (const auto& f : *fields) {
        if (!first) s += ", ";
        first = false;
        s += f + "=" + py::repr(self.attr(f.c_str())).cast<std::string>();
      }
      return s + ")";
    });
    cls_.def("__eq__", [fields](const py::object& a, const py::object& b) {
      if (!py::isinstance(b, a.get_type())) return false;
      return to_dict(a, *fields).equal(to_dict(b, *fields));
    });
    cls_.def("__copy__", [](const T& self) { return T(self); });
    cls_.def("__deepcopy__", [](const T& self, const py::dict&) { return T(self); });
    cls_.def(py::pickle([fields](const py::object& self) { return to_dict(self, *fields); },
                        [fields, elems](const py::dict& d) {
                          T value{};
                          py::object self = py::cast(value);
                          apply(self, d, *fields, *elems);
                          return self.cast<T>();
                        }));
    return cls_;
  }

 private:
  // Docstrings built from the field lists live as long as the module (pybind11 keeps pointers).
  static const char* field_doc(const char* doc, const char* unit) {
    return field_docstring(doc, unit);
  }

  using ElementTypes = std::map<std::string, std::function<py::object(const py::handle&)>>;

  static py::object plain(const py::object& v) {
    if (py::hasattr(v, "to_dict")) return v.attr("to_dict")();
    if (py::hasattr(v, "name") && py::hasattr(v, "value") &&
        py::hasattr(v.get_type(), "__members__")) {
      return v.attr("name");  // enums by name: readable config files
    }
    if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
      py::list out;
      for (auto item : v) out.append(plain(py::reinterpret_borrow<py::object>(item)));
      return std::move(out);
    }
    return v;
  }
  static py::dict to_dict(const py::object& self, const std::vector<std::string>& fields) {
    py::dict d;
    for (const auto& f : fields) d[f.c_str()] = plain(self.attr(f.c_str()));
    return d;
  }
  static void apply(py::object& self, const py::dict& d, const std::vector<std::string>& fields,
                    const ElementTypes& elems) {
    for (auto item : d) {
      const std::string key = py::str(item.first);
      bool known = false;
      for (const auto& f : fields) known = known || f == key;
      if (!known) {
        throw py::type_error("unknown field '" + key + "' for " +
                             py::str(self.get_type().attr("__name__")).cast<std::string>());
      }
      py::object current = self.attr(key.c_str());
      py::object value = py::reinterpret_borrow<py::object>(item.second);
      const auto elem = elems.find(key);
      if (elem != elems.end() &&
          (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value))) {
        py::list converted;
        for (auto e : value) {
          converted.append(py::isinstance<py::dict>(e) ? elem->second(e)
                                                       : py::reinterpret_borrow<py::object>(e));
        }
        value = converted;
      } else if (py::isinstance<py::dict>(value) && py::hasattr(current, "from_dict")) {
        value = current.get_type().attr("from_dict")(value);
      } else if (py::isinstance<py::str>(value) && py::hasattr(current, "name") &&
                 py::hasattr(current.get_type(), "__members__")) {
        py::dict members = current.get_type().attr("__members__");
        if (!members.contains(value)) {
          throw py::value_error("unknown value '" + value.cast<std::string>() + "' for field '" +
                                key + "'");
        }
        value = members[value];
      }
      self.attr(key.c_str()) = value;
    }
  }

  py::class_<T> cls_;
  std::string name_;
  std::shared_ptr<std::vector<std::string>> fields_ = std::make_shared<std::vector<std::string>>();
  std::shared_ptr<ElementTypes> element_types_ = std::make_shared<ElementTypes>();
};

/// C++ objects that a call is using while it released the GIL (guarded by the GIL: only
/// touched while holding it). bindings/module.cpp refuses any call that passes one of them.
inline std::set<const void*>& busy_objects() {
  static std::set<const void*> busy;
  return busy;
}

/// Marks objects as in use for the lifetime of the guard. Construct it (with the GIL held)
/// before releasing the GIL, so that it is destroyed after the GIL is taken back. A second use
/// of a busy object raises RuntimeError naming `what`.
class BusyGuard {
 public:
  BusyGuard(std::initializer_list<const void*> objects, const char* what) {
    for (const void* p : objects) {
      if (busy_objects().count(p) != 0) {
        release();
        throw std::runtime_error(std::string(what) +
                                 ": the object is in use by another thread (a call that released "
                                 "the GIL is still running on it); use one object per thread");
      }
      busy_objects().insert(p);
      held_.push_back(p);
    }
  }
  BusyGuard(const BusyGuard&) = delete;
  BusyGuard& operator=(const BusyGuard&) = delete;
  ~BusyGuard() { release(); }

 private:
  void release() {
    for (const void* p : held_) busy_objects().erase(p);
    held_.clear();
  }
  std::vector<const void*> held_;
};

/// Installs the class-wide guards on module `m` (bindings/module.cpp): every bound function and
/// method refuses objects created without __init__ and objects busy in another thread, and
/// every enumeration refuses values outside its set.
void install_object_guards(py::module_& m);

void bind_core(py::module_& m);
void bind_friction(py::module_& m);
void bind_filters(py::module_& m);
void bind_control(py::module_& m);
void bind_sim(py::module_& m);
void bind_campaign(py::module_& m);  ///< bindings/campaign.cpp: the Monte-Carlo campaign
void bind_hw(py::module_& m);        ///< bindings/hw.cpp: device adapters, virtual prototype

}  // namespace dualmotor::py_bindings
