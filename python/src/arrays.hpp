// Arrays across the buffer protocol, without NumPy's C API (whose headers
// tie a module to one NumPy major version): inputs are read through
// PyObject_GetBuffer with their format, item size, shape and strides
// checked here; outputs are NumPy arrays made by calling numpy.empty and
// written through their buffers.
#pragma once

#include <pybind11/pybind11.h>

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

namespace vmfer::py {

namespace pyb = pybind11;

/// The element types the package reads.
enum class Elem {
  Float32,  ///< float32 only: features, feedback
  Index,    ///< any integer type, read as uint64 (negative values refused)
  Flag,     ///< bool, integer or floating-point, read as float32 0 or 1
};

/// A read-only, C-contiguous view of an input array. Anything with the
/// buffer protocol is read in place when its layout allows (a NumPy array,
/// a memoryview, a torch tensor's .numpy()); a list or tuple, or an object
/// that only NumPy can convert (a CPU torch tensor), goes through
/// numpy.asarray first (Python numbers, lists and tuples as float32 when
/// float32 is asked for). Wrong types raise TypeError, wrong shapes
/// ValueError, both naming `name`.
class Input {
 public:
  Input(pyb::handle obj, const char *name, Elem elem);
  ~Input();
  Input(const Input &) = delete;
  Input &operator=(const Input &) = delete;

  int ndim() const { return int(shape_.size()); }
  uint64_t dim(int i) const { return shape_[std::size_t(i)]; }
  uint64_t size() const;
  /// Raises ValueError unless the shape is `want` (entries of -1 match any
  /// length); `what` names the dimensions ("(n,)", "(K, n, A)").
  void expect(std::initializer_list<int64_t> want, const char *what) const;
  const float *floats() const { return static_cast<const float *>(data_); }
  /// The values as uint64 (read in place for 8-byte unsigned data).
  const uint64_t *indices() const { return indices_; }
  /// Flag values as 0 or 1.
  const float *flags() const { return flags_.data(); }

 private:
  void take(pyb::handle obj);
  void read_flags(char code);    // Elem::Flag: to 0 or 1
  void read_indices(char code);  // Elem::Index: to uint64
  std::string name_;
  Elem elem_;
  Py_buffer view_{};
  bool held_ = false;
  pyb::object keep_;  // a converted copy, when one was made
  const void *data_ = nullptr;
  std::vector<uint64_t> shape_;
  const uint64_t *indices_ = nullptr;
  std::vector<uint64_t> converted_;
  std::vector<float> flags_;
};

/// A new NumPy array of the given shape and dtype ("float32", "uint64"),
/// and a pointer to its (C-contiguous, writable) data.
pyb::object new_array(std::initializer_list<Py_ssize_t> shape,
                      const char *dtype, void **data);

/// A bytes object holding a copy of `data`.
pyb::bytes to_bytes(const std::vector<uint8_t> &data);
/// The contents of a bytes-like object (bytes, bytearray, memoryview).
std::vector<uint8_t> from_bytes(pyb::handle obj, const char *name);

}  // namespace vmfer::py
