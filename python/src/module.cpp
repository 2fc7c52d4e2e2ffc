// vmfer._vmfer: the compiled part of the Python package (python/vmfer/),
// over the host's core library (host/core): the plugin loader, the instance
// handles, parameter validation. The Python layer (vmfer/__init__.py)
// gives it its public names.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "core/errors.hpp"
#include "plugins.hpp"

namespace vmfer::py {
void bind_sampler(pyb::module_ &m);
void bind_replay(pyb::module_ &m);
}  // namespace vmfer::py

PYBIND11_MODULE(_vmfer, m) {
  namespace py = vmfer::py;
  m.doc() = "vmfer's host library: plugins, samplers, replay";
  // The program's two kinds of error: configuration (exit code 2) and run
  // time (exit code 1), as Python exceptions of the nearest built-in kind.
  pybind11::register_exception<vmfer::host::ConfigError>(m, "ConfigError",
                                                         PyExc_ValueError);
  pybind11::register_exception<vmfer::host::RunError>(m, "RunError",
                                                      PyExc_RuntimeError);
  m.attr("version") = VMFER_VERSION;
  py::set_builtin_dir_from_module();
  py::bind_plugins(m);
  py::bind_sampler(m);
  py::bind_replay(m);
}
