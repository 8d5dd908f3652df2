#pragma once
/// numpy arrays in and out of the C++ types. Inputs: (N, 3) arrays of float32 or float64 in any
/// layout (C, Fortran or strided views) are read through their strides, so the only copy is the
/// one into the C++ type; integer arrays and lists are converted first. Outputs: read-only views
/// of a Cloud's arrays (kept alive by their owner), or new arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <string>
#include <vector>

namespace fcgrasp::python {

namespace py = pybind11;

/// The rows of an (N, 3) array. Throws InputError(name, ...) for another shape, a dtype that is
/// not a real number (bool, complex, object, strings) or, with `finite`, a NaN or infinity.
std::vector<Eigen::Vector3d> read_rows3d(const py::handle& array, const std::string& name,
                                         bool finite = true);
std::vector<Eigen::Vector3f> read_rows3f(const py::handle& array, const std::string& name,
                                         bool finite = true);
/// The values of an (n,) array of real numbers. Throws InputError(name, ...) for another shape.
std::vector<float> read_values(const py::handle& array, const std::string& name, std::size_t n);

/// A read-only (N, 3) float32 view of `rows`, kept alive by `owner`.
py::array view_rows(const std::vector<Eigen::Vector3f>& rows, py::handle owner);
/// A read-only (n,) float32 view of `values`, kept alive by `owner`.
py::array view_values(const std::vector<float>& values, py::handle owner);

/// A new float64 array of `shape`, C order, and its data to fill.
py::array_t<double> new_doubles(const std::vector<py::ssize_t>& shape, double** data);

}  // namespace fcgrasp::python
