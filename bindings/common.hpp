// SPDX-License-Identifier: MIT
#pragma once
// Shared helpers for the binding modules: Validation -> ValueError, and a binder that gives a
// plain parameter struct keyword construction, repr, equality, dict round trips and pickling.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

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

  py::class_<T>& cls() { return cls_; }

  py::class_<T>& finish() {
    auto fields = fields_;
    const std::string cname = name_;
    cls_.def(py::init([fields](const py::kwargs& kw) {
               T value{};
               py::object self = py::cast(value);
               apply(self, kw, *fields);
               return self.cast<T>();
             }),
             "Keyword construction; omitted fields keep their defaults.");
    cls_.def(
        "to_dict", [fields](const py::object& self) { return to_dict(self, *fields); },
        "The fields as a (nested) dict of plain Python values.");
    cls_.def_static(
        "from_dict",
        [fields](const py::dict& d) {
          T value{};
          py::object self = py::cast(value);
          apply(self, d, *fields);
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
                        [fields](const py::dict& d) {
                          T value{};
                          py::object self = py::cast(value);
                          apply(self, d, *fields);
                          return self.cast<T>();
                        }));
    return cls_;
  }

 private:
  static py::dict to_dict(const py::object& self, const std::vector<std::string>& fields) {
    py::dict d;
    for (const auto& f : fields) {
      py::object v = self.attr(f.c_str());
      if (py::hasattr(v, "to_dict")) {
        d[f.c_str()] = v.attr("to_dict")();
      } else if (py::hasattr(v, "name") && py::hasattr(v, "value")) {
        d[f.c_str()] = v.attr("name");  // enums by name: readable config files
      } else {
        d[f.c_str()] = v;
      }
    }
    return d;
  }
  static void apply(py::object& self, const py::dict& d, const std::vector<std::string>& fields) {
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
      if (py::isinstance<py::dict>(value) && py::hasattr(current, "from_dict")) {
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
};

void bind_core(py::module_& m);

}  // namespace dualmotor::py_bindings
