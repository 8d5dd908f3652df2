#include "arrays.hpp"

#include <cmath>
#include <cstring>

#include "grasp/error.hpp"

namespace fcgrasp::python {
namespace {

std::string shape_text(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + (a.ndim() == 1 ? ",)" : ")");
}

/// `object` as an array of float32 or float64 without a copy when it is one already; integer
/// arrays and nested lists are converted to float64.
py::array as_real_array(const py::handle& object, const std::string& name) {
    if (object.is_none()) throw InputError(name, "is None; expected an array of numbers");
    py::array a = py::array::ensure(object);
    if (!a) throw InputError(name, "is not an array of numbers");
    const char kind = a.dtype().kind();
    if (kind == 'f' && (a.itemsize() == 4 || a.itemsize() == 8)) return a;
    if (kind == 'i' || kind == 'u' || (kind == 'f' && a.itemsize() == 2))
        return py::array_t<double, py::array::forcecast>::ensure(a);
    throw InputError(name, "has dtype " + std::string(py::str(a.dtype())) +
                               "; expected float32 or float64 numbers");
}

template <class T>
T element(const char* p) {
    T v;
    std::memcpy(&v, p, sizeof(T));  // strided views need not be aligned
    return v;
}

template <class Row>
std::vector<Row> read_rows(const py::handle& object, const std::string& name, bool finite) {
    const py::array a = as_real_array(object, name);
    if (a.ndim() != 2 || a.shape(1) != 3)
        throw InputError(name, "has shape " + shape_text(a) + "; expected (N, 3)");
    const auto n = static_cast<std::size_t>(a.shape(0));
    const char* base = static_cast<const char*>(a.data());
    const py::ssize_t s0 = a.strides(0), s1 = a.strides(1);
    const bool single = a.itemsize() == 4;
    std::vector<Row> rows(n);
    for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) {
            const char* p = base + static_cast<py::ssize_t>(i) * s0 + k * s1;
            const double v = single ? element<float>(p) : element<double>(p);
            if (finite && !std::isfinite(v))
                throw InputError(name, "row " + std::to_string(i) + " has a non-finite value");
            rows[i][k] = static_cast<typename Row::Scalar>(v);
        }
    return rows;
}

}  // namespace

std::vector<Eigen::Vector3d> read_rows3d(const py::handle& array, const std::string& name,
                                         bool finite) {
    return read_rows<Eigen::Vector3d>(array, name, finite);
}

std::vector<Eigen::Vector3f> read_rows3f(const py::handle& array, const std::string& name,
                                         bool finite) {
    return read_rows<Eigen::Vector3f>(array, name, finite);
}

std::vector<float> read_values(const py::handle& object, const std::string& name, std::size_t n) {
    const py::array a = as_real_array(object, name);
    if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n)
        throw InputError(name, "has shape " + shape_text(a) + "; expected (" + std::to_string(n) +
                                   ",), one value a point");
    const char* base = static_cast<const char*>(a.data());
    const bool single = a.itemsize() == 4;
    std::vector<float> values(n);
    for (std::size_t i = 0; i < n; ++i) {
        const char* p = base + static_cast<py::ssize_t>(i) * a.strides(0);
        values[i] = static_cast<float>(single ? element<float>(p) : element<double>(p));
    }
    return values;
}

py::array view_rows(const std::vector<Eigen::Vector3f>& rows, py::handle owner) {
    static float empty[3] = {0, 0, 0};
    const float* data = rows.empty() ? empty : rows.front().data();
    py::array a(py::dtype::of<float>(), {static_cast<py::ssize_t>(rows.size()), py::ssize_t{3}},
                {py::ssize_t{sizeof(Eigen::Vector3f)}, py::ssize_t{sizeof(float)}}, data, owner);
    a.attr("flags").attr("writeable") = false;
    return a;
}

py::array view_values(const std::vector<float>& values, py::handle owner) {
    static float empty[1] = {0};
    const float* data = values.empty() ? empty : values.data();
    py::array a(py::dtype::of<float>(), {static_cast<py::ssize_t>(values.size())},
                {py::ssize_t{sizeof(float)}}, data, owner);
    a.attr("flags").attr("writeable") = false;
    return a;
}

py::array_t<double> new_doubles(const std::vector<py::ssize_t>& shape, double** data) {
    py::array_t<double> a(shape);
    *data = a.mutable_data();
    return a;
}

}  // namespace fcgrasp::python
