#include "arrays.hpp"

#include <cstring>

namespace vmfer::py {

namespace {

/// numpy.<name>, looked up once and kept for the life of the process (never
/// released, so nothing is freed after the interpreter has finalized).
pyb::handle numpy_attr(const char *name) {
  static pyb::handle numpy = pyb::module_::import("numpy").release();
  return pyb::object(numpy.attr(name)).release();
}

pyb::handle asarray() {
  static pyb::handle f = numpy_attr("asarray");
  return f;
}
pyb::handle ascontiguousarray() {
  static pyb::handle f = numpy_attr("ascontiguousarray");
  return f;
}
pyb::handle empty() {
  static pyb::handle f = numpy_attr("empty");
  return f;
}
pyb::handle dtype_of(const char *dtype) {
  static pyb::handle f32 = numpy_attr("float32");
  static pyb::handle u64 = numpy_attr("uint64");
  return std::strcmp(dtype, "float32") == 0 ? f32 : u64;
}

/// The format code without a native byte-order or alignment prefix; ""
/// for a format that is not native.
std::string native_code(const char *format) {
  std::string f = format ? format : "B";
  if (!f.empty() && (f[0] == '@' || f[0] == '=')) f.erase(0, 1);
  if (!f.empty() && f[0] == '<') f.erase(0, 1);  // little-endian machines
  return f.size() == 1 ? f : std::string();
}

bool is_integer_code(char c) {
  return std::strchr("bBhHiIlLqQnN", c) != nullptr;
}
bool is_unsigned_code(char c) { return std::strchr("BHILQN", c) != nullptr; }

std::string shape_text(const std::vector<uint64_t> &shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i)
    s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace

Input::Input(pyb::handle obj, const char *name, Elem elem)
    : name_(name), elem_(elem) {
  if (obj.is_none())
    throw pyb::type_error(name_ + ": expected an array, got None");
  if (!PyObject_CheckBuffer(obj.ptr())) {
    // Lists and tuples of numbers take the element type asked for; other
    // objects (a torch tensor) keep theirs, so a wrong dtype is reported.
    const bool sequence = PyList_Check(obj.ptr()) || PyTuple_Check(obj.ptr()) ||
                          PyFloat_Check(obj.ptr()) || PyLong_Check(obj.ptr());
    keep_ = sequence && elem == Elem::Float32
                ? asarray()(obj, dtype_of("float32"))
                : asarray()(obj);
    obj = keep_;
  }
  take(obj);
}

void Input::take(pyb::handle obj) {
  if (PyObject_GetBuffer(obj.ptr(), &view_, PyBUF_RECORDS_RO) != 0)
    throw pyb::error_already_set();
  held_ = true;
  const std::string code = native_code(view_.format);
  const char c = code.empty() ? '?' : code[0];
  const bool integer =
      is_integer_code(c) && view_.itemsize >= 1 && view_.itemsize <= 8;
  const bool ok = elem_ == Elem::Float32 ? (c == 'f' && view_.itemsize == 4)
                  : elem_ == Elem::Index ? integer
                                         : (integer || c == '?' ||
                                            (c == 'f' && view_.itemsize == 4) ||
                                            (c == 'd' && view_.itemsize == 8));
  if (!ok)
    throw pyb::type_error(
        name_ + ": expected " +
        (elem_ == Elem::Float32 ? "float32 values"
         : elem_ == Elem::Index ? "integer values"
                                : "bool or numeric values") +
        ", got an array of format '" + (view_.format ? view_.format : "B") +
        "' (item size " + std::to_string(view_.itemsize) + ")" +
        (elem_ == Elem::Float32 ? "; convert with .astype(numpy.float32)"
                                : ""));
  shape_.assign(std::size_t(view_.ndim), 0);
  for (int i = 0; i < view_.ndim; ++i)
    shape_[std::size_t(i)] = uint64_t(view_.shape[i]);
  // C-contiguous? (Strides of dimensions of length 1 do not matter.)
  bool contiguous = true;
  if (view_.strides) {
    Py_ssize_t step = view_.itemsize;
    for (int i = view_.ndim - 1; i >= 0; --i) {
      if (view_.shape[i] > 1 && view_.strides[i] != step) contiguous = false;
      step *= view_.shape[i];
    }
  }
  if (!contiguous) {
    pyb::object copy = ascontiguousarray()(obj);
    PyBuffer_Release(&view_);
    held_ = false;
    keep_ = copy;
    take(keep_);
    return;
  }
  data_ = view_.buf;
  if (elem_ == Elem::Float32) return;
  if (elem_ == Elem::Flag) {
    read_flags(c);
  } else if (is_unsigned_code(c) && view_.itemsize == 8) {
    indices_ = static_cast<const uint64_t *>(data_);
  } else {
    read_indices(c);
  }
}

void Input::read_flags(char c) {
  const uint64_t n = size();
  flags_.resize(n);
  const auto *bytes = static_cast<const unsigned char *>(data_);
  const std::size_t w = std::size_t(view_.itemsize);
  for (uint64_t i = 0; i < n; ++i) {
    const unsigned char *p = bytes + i * w;
    bool set = false;
    if (c == 'f') {
      float x;
      std::memcpy(&x, p, 4);
      set = x != 0.0f;
    } else if (c == 'd') {
      double x;
      std::memcpy(&x, p, 8);
      set = x != 0.0;
    } else {
      for (std::size_t b = 0; b < w; ++b) set = set || p[b] != 0;
    }
    flags_[i] = set ? 1.0f : 0.0f;
  }
}

void Input::read_indices(char c) {
  const uint64_t n = size();
  converted_.resize(n);
  const auto *bytes = static_cast<const unsigned char *>(data_);
  const bool is_signed = !is_unsigned_code(c);
  for (uint64_t i = 0; i < n; ++i) {
    const unsigned char *p = bytes + i * uint64_t(view_.itemsize);
    int64_t v = 0;
    uint64_t u = 0;
    switch (view_.itemsize) {
      case 1:
        is_signed ? v = *reinterpret_cast<const int8_t *>(p) : u = *p;
        break;
      case 2: {
        int16_t s;
        uint16_t t;
        std::memcpy(&s, p, 2);
        std::memcpy(&t, p, 2);
        is_signed ? v = s : u = t;
        break;
      }
      case 4: {
        int32_t s;
        uint32_t t;
        std::memcpy(&s, p, 4);
        std::memcpy(&t, p, 4);
        is_signed ? v = s : u = t;
        break;
      }
      default: {
        std::memcpy(&v, p, 8);
        std::memcpy(&u, p, 8);
        break;
      }
    }
    if (is_signed && v < 0)
      throw pyb::value_error(name_ + "[" + std::to_string(i) +
                             "] = " + std::to_string(v) + " is negative");
    converted_[i] = is_signed ? uint64_t(v) : u;
  }
  indices_ = converted_.data();
}

Input::~Input() {
  if (held_) PyBuffer_Release(&view_);
}

uint64_t Input::size() const {
  uint64_t n = 1;
  for (uint64_t d : shape_) n *= d;
  return n;
}

void Input::expect(std::initializer_list<int64_t> want,
                   const char *what) const {
  bool ok = want.size() == shape_.size();
  std::vector<uint64_t> wanted;
  std::size_t i = 0;
  for (int64_t w : want) {
    if (ok && w >= 0 && shape_[i] != uint64_t(w)) ok = false;
    wanted.push_back(w >= 0 ? uint64_t(w)
                            : (i < shape_.size() ? shape_[i] : 0));
    ++i;
  }
  if (!ok)
    throw pyb::value_error(name_ + ": expected shape " + what + " = " +
                           shape_text(wanted) + ", got " + shape_text(shape_));
}

pyb::object new_array(std::initializer_list<Py_ssize_t> shape,
                      const char *dtype, void **data) {
  // The C API directly: this runs for every array of every draw.
  pyb::object dims;
  if (shape.size() == 1) {
    dims =
        pyb::reinterpret_steal<pyb::object>(PyLong_FromSsize_t(*shape.begin()));
  } else {
    dims = pyb::reinterpret_steal<pyb::object>(
        PyTuple_New(Py_ssize_t(shape.size())));
    Py_ssize_t i = 0;
    for (Py_ssize_t d : shape)
      PyTuple_SET_ITEM(dims.ptr(), i++, PyLong_FromSsize_t(d));
  }
  pyb::object a =
      pyb::reinterpret_steal<pyb::object>(PyObject_CallFunctionObjArgs(
          empty().ptr(), dims.ptr(), dtype_of(dtype).ptr(), nullptr));
  if (!a) throw pyb::error_already_set();
  Py_buffer v{};
  if (PyObject_GetBuffer(a.ptr(), &v, PyBUF_WRITABLE) != 0)
    throw pyb::error_already_set();
  *data = v.buf;  // stays valid while `a` lives: it owns its memory
  PyBuffer_Release(&v);
  return a;
}

pyb::bytes to_bytes(const std::vector<uint8_t> &data) {
  return pyb::bytes(reinterpret_cast<const char *>(data.data()), data.size());
}

std::vector<uint8_t> from_bytes(pyb::handle obj, const char *name) {
  Py_buffer v{};
  if (!PyObject_CheckBuffer(obj.ptr()) ||
      PyObject_GetBuffer(obj.ptr(), &v, PyBUF_C_CONTIGUOUS) != 0) {
    PyErr_Clear();
    throw pyb::type_error(std::string(name) +
                          ": expected bytes (what save() returned)");
  }
  const auto *p = static_cast<const uint8_t *>(v.buf);
  std::vector<uint8_t> out(p, p + v.len);
  PyBuffer_Release(&v);
  return out;
}

}  // namespace vmfer::py
