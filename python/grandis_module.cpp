// The grandis Python module: the scene, the closed forms, the discharge M(t), Q(t), the
// DEM silo run and the exponential-rate fit, with NumPy arrays for every series.
// Errors: grandis::invalid_parameter -> grandis.InvalidParameter (a ValueError with
// .parameter, .value, .valid_range); grandis::model_breakdown -> grandis.ModelBreakdown,
// solver failures -> grandis.SolverFailure (both RuntimeError). See docs/python.md.
// The compiled part of the grandis package: grandis/__init__.py re-exports it, and
// grandis/__init__.pyi holds its types and signatures.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <charconv>
#include <csignal>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <unistd.h>
#include <utility>
#include <variant>
#include <vector>

#include <grandis/core/csv.hpp>
#include <grandis/core/scene_parameters.hpp>
#include <grandis/core/validation.hpp>
#include <grandis/dem/silo.hpp>
#include <grandis/dynamics/discharge.hpp>
#include <grandis/energy/final_stage.hpp>
#include <grandis/grandis.hpp>
#include <grandis/analysis/fits.hpp>
#include <grandis/core/version.hpp>
#include <grandis/study/point_file.hpp>
#include <grandis/study/report_files.hpp>
#include <grandis/study/scheduler.hpp>

namespace py = pybind11;
using namespace grandis;

namespace {

// ---- errors ------------------------------------------------------------------------------

PyObject* invalid_parameter_type = nullptr;  // grandis.InvalidParameter(ValueError)
PyObject* model_breakdown_type = nullptr;    // grandis.ModelBreakdown(RuntimeError)
PyObject* solver_failure_type = nullptr;     // grandis.SolverFailure(RuntimeError)

/// Raises grandis.InvalidParameter with its attributes set.
[[noreturn]] void raise_invalid(const std::string& message, const std::string& parameter, py::object value,
                                const std::string& valid_range) {
    py::object err = py::reinterpret_borrow<py::object>(invalid_parameter_type)(message);
    err.attr("parameter") = parameter;
    err.attr("value") = std::move(value);
    err.attr("valid_range") = valid_range;
    PyErr_SetObject(invalid_parameter_type, err.ptr());
    throw py::error_already_set();
}

/// A keyword with a value outside a set of names (model, solver, ...).
[[noreturn]] void raise_invalid_choice(const std::string& parameter, const std::string& value,
                                       const std::string& choices) {
    raise_invalid("invalid parameter " + parameter + " = '" + value + "': valid values are " + choices, parameter,
                  py::str(value), choices);
}

void translate(std::exception_ptr p) {
    try {
        if (p) std::rethrow_exception(p);
    } catch (const invalid_parameter& e) {
        py::object err = py::reinterpret_borrow<py::object>(invalid_parameter_type)(e.what());
        err.attr("parameter") = e.parameter();
        err.attr("value") = e.value();
        err.attr("valid_range") = e.valid_range();
        PyErr_SetObject(invalid_parameter_type, err.ptr());
    } catch (const model_breakdown& e) {
        PyErr_SetString(model_breakdown_type, e.what());
    } catch (const dynamics::solver_failure& e) {
        PyErr_SetString(solver_failure_type, e.what());
    }
}

// ---- keyword fields ----------------------------------------------------------------------

/// One keyword of a class: its name, its description (unit) and where it lives.
template <class Target>
struct field {
    const char* name;
    const char* doc;
    std::function<double&(Target&)> ref;
};

/// The scene's keywords, from its table (core/scene_parameters.hpp): the API names, their
/// descriptions with unit and range, in the table's order.
const std::vector<field<scene<double>>>& scene_fields() {
    using S = scene<double>;
    static const std::vector<std::string> docs = [] {
        std::vector<std::string> d;
        for (const auto& p : scene_parameters) d.push_back(p.description_text() + ", in " + p.range_text());
        return d;
    }();
    static const std::vector<field<S>> f = [] {
        std::vector<field<S>> v;
        for (std::size_t i = 0; i < scene_parameters.size(); ++i) {
            const std::string_view name = scene_parameters[i].name;  // a string literal: NUL-terminated
            v.push_back({name.data(), docs[i].c_str(), [name](S& s) -> double& { return *scene_field(s, name); }});
        }
        return v;
    }();
    return f;
}

/// grandis.scene_parameters(): the table as a list of dicts.
py::list scene_parameter_list() {
    py::list out;
    const scene<double> defaults{};
    for_each_scene_parameter(defaults, [&](const scene_parameter& p, double value) {
        py::dict d;
        d["name"] = std::string(p.name);
        d["flag"] = "--" + std::string(p.flag);
        d["key"] = std::string(p.key);
        d["key_with_unit"] = p.key_with_unit();
        d["unit"] = std::string(p.unit);
        d["lower"] = p.lower;
        d["lower_closed"] = p.lower_closed;
        d["upper"] = p.upper;
        d["upper_closed"] = p.upper_closed;
        d["range"] = p.range_text();
        d["theory"] = (p.use & used_by_theory) != 0;
        d["dem"] = (p.use & used_by_dem) != 0;
        d["physical"] = (p.use & physical) != 0;
        d["default"] = value;
        d["description"] = p.description_text();
        out.append(d);
    });
    return out;
}

/// The name of a Python object's type, for messages.
std::string type_name(py::handle v) { return py::str(py::type::handle_of(v).attr("__name__")); }

/// repr(v) as a message echoes it: at most 60 characters.
std::string short_repr(py::handle v) {
    std::string r = py::repr(v);
    return r.size() <= 60 ? r : r.substr(0, 57) + "...";
}

/// Whether v is a bool: Python's or NumPy's (both convert to numbers, neither is one here).
bool is_bool(py::handle v) {
    if (py::isinstance<py::bool_>(v)) return true;
    static const py::object numpy_bool = py::module_::import("numpy").attr("bool_");
    return py::isinstance(v, numpy_bool);
}

/// A float from an argument: a Python or NumPy real number (a bool, a str or another type is
/// a TypeError naming the argument; an int beyond the double range is InvalidParameter).
double as_double(const char* name, py::handle v) {
    if (is_bool(v) || !(py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v) || py::hasattr(v, "__float__")))
        throw py::type_error(std::string(name) + " must be a real number, got " + type_name(v));
    const double x = PyFloat_AsDouble(v.ptr());
    if (x == -1.0 && PyErr_Occurred()) {  // OverflowError (10**400) or a __float__ that raised
        PyErr_Clear();
        raise_invalid("invalid parameter " + std::string(name) + " = " + short_repr(v) +
                          ": valid range is finite real numbers (this one has no float)",
                      name, py::reinterpret_borrow<py::object>(v), "finite real numbers");
    }
    return x;
}

/// An integer from an argument: a Python int or a NumPy integer (anything with __index__
/// that is not a bool); a float, even 5.0, is a TypeError naming the argument, as NumPy
/// refuses a float where it needs an index. Outside [lo, hi]: InvalidParameter.
long long as_count(const char* name, py::handle v, long long lo, long long hi, const std::string& range) {
    if (is_bool(v) || py::isinstance<py::float_>(v) || !py::hasattr(v, "__index__"))
        throw py::type_error(std::string(name) + " must be an integer, got " + type_name(v));
    const py::object index = py::reinterpret_steal<py::object>(PyNumber_Index(v.ptr()));
    if (!index) throw py::error_already_set();
    int overflow = 0;
    const long long n = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
    if (overflow != 0 || n < lo || n > hi)
        raise_invalid("invalid parameter " + std::string(name) + " = " + short_repr(index) + ": valid range is " + range, name,
                      index, range);
    return n;
}

/// A seed: an integer in [0, 2^64 - 1], the range of `grandis dem --seed`.
std::uint64_t as_seed(const char* name, py::handle v) {
    const char* range = "[0, 2^64 - 1]";
    if (is_bool(v) || py::isinstance<py::float_>(v) || !py::hasattr(v, "__index__"))
        throw py::type_error(std::string(name) + " must be an integer, got " + type_name(v));
    const py::object index = py::reinterpret_steal<py::object>(PyNumber_Index(v.ptr()));
    if (!index) throw py::error_already_set();
    const unsigned long long n = PyLong_AsUnsignedLongLong(index.ptr());
    if (n == static_cast<unsigned long long>(-1) && PyErr_Occurred()) {  // negative or beyond 2^64 - 1
        PyErr_Clear();
        raise_invalid("invalid parameter " + std::string(name) + " = " + short_repr(index) + ": valid range is " + range, name,
                      index, range);
    }
    return static_cast<std::uint64_t>(n);
}

/// Sets the fields named in kwargs (TypeError for an unknown one); returns the keys used.
template <class Target>
void apply_fields(Target& t, const std::vector<field<Target>>& fields, const py::dict& kw, const char* what,
                  std::vector<std::string>* rest = nullptr) {
    for (auto item : kw) {
        const std::string key = py::str(item.first);
        bool found = false;
        for (const auto& f : fields)
            if (key == f.name) {
                f.ref(t) = as_double(f.name, item.second);
                found = true;
                break;
            }
        if (!found) {
            if (rest) {
                rest->push_back(key);
                continue;
            }
            std::string names;
            for (const auto& f : fields) names += (names.empty() ? "" : ", ") + std::string(f.name);
            throw py::type_error(std::string(what) + "() got an unexpected keyword argument '" + key +
                                 "'; the keywords are " + names);
        }
    }
}

/// A Python scene: immutable and validated at construction.
struct py_scene {
    scene<double> s;
};

std::string scene_repr(const scene<double>& s0) {
    auto s = s0;
    std::string out = "grandis.Scene(";
    bool first = true;
    for (const auto& f : scene_fields()) {  // Python's shortest round-trip repr of each float
        out += (first ? "" : ", ") + std::string(f.name) + "=" + std::string(py::repr(py::float_(f.ref(s))));
        first = false;
    }
    return out + ")";
}

/// The scene's keywords and values, in the order of scene_fields() (as_dict, pickling).
py::dict scene_dict(const scene<double>& s0) {
    auto s = s0;
    py::dict d;
    for (const auto& f : scene_fields()) d[f.name] = f.ref(s);
    return d;
}

/// A validated scene from keywords (Scene(**kw), and the state of a pickled one).
py_scene scene_from(const py::dict& kw, const char* what) {
    py_scene p;
    apply_fields(p.s, scene_fields(), kw, what);
    validate(p.s);
    return p;
}

bool same_scene(const scene<double>& a0, const scene<double>& b0) {
    auto a = a0;
    auto b = b0;
    for (const auto& f : scene_fields())
        if (!(f.ref(a) == f.ref(b))) return false;
    return true;
}

// ---- closures ----------------------------------------------------------------------------

/// closure=None / "walters": from the scene; "hagen": flow::hagen_closure; or a Closure.
using closure_arg = std::variant<std::monostate, std::string, flow::closure<double>>;

std::optional<flow::closure<double>> closure_of(const scene<double>& s, const closure_arg& c) {
    if (std::holds_alternative<flow::closure<double>>(c)) return std::get<flow::closure<double>>(c);
    if (std::holds_alternative<std::string>(c)) {
        const auto& name = std::get<std::string>(c);
        if (name == "hagen") return flow::hagen_closure(s.constants.mu_o, s.constants.beta);
        if (name != "walters") raise_invalid_choice("closure", name, "'walters', 'hagen' or a grandis.Closure");
    }
    return std::nullopt;
}

flow::closure<double> resolved_closure(const scene<double>& s, const closure_arg& c) {
    auto o = closure_of(s, c);
    return o ? *o : flow::closure_from_scene(s);
}

// ---- names of the dynamics' enums ---------------------------------------------------------

dynamics::model model_from(const std::string& name) {
    using dynamics::model;
    if (name == "automatic" || name == "auto") return model::automatic;
    if (name == "quasi-static" || name == "quasi_static") return model::quasi_static;
    if (name == "orifice-plate" || name == "orifice_plate") return model::orifice_plate;
    if (name == "inertial") return model::inertial;
    raise_invalid_choice("model", name, "'automatic', 'quasi-static', 'orifice-plate', 'inertial'");
}

dynamics::solver solver_from(const std::string& name) {
    using dynamics::solver;
    if (name == "automatic") return solver::automatic;  // as model='automatic'
    for (solver m : {solver::automatic, solver::quadrature, solver::cvode_bdf, solver::cvode_adams, solver::dopri5,
                     solver::rk4})
        if (name == dynamics::to_string(m)) return m;
    raise_invalid_choice("solver", name, "'auto', 'quadrature', 'cvode-bdf', 'cvode-adams', 'dopri5', 'rk4'");
}

dynamics::start start_from(const std::string& name) {
    if (name == "rest") return dynamics::start::rest;
    if (name == "quasi-static" || name == "quasi_static") return dynamics::start::quasi_static;
    raise_invalid_choice("start", name, "'rest', 'quasi-static'");
}

const char* model_name(dynamics::model m) {
    switch (m) {
    case dynamics::model::quasi_static: return "quasi-static";
    case dynamics::model::orifice_plate: return "orifice-plate";
    case dynamics::model::inertial: return "inertial";
    case dynamics::model::automatic: return "automatic";
    }
    return "?";
}

/// f applied to each element of x (a float, a sequence or a NumPy array): a float for a
/// scalar, else an array of x's shape.
using double_array = py::array_t<double, py::array::c_style | py::array::forcecast>;
template <class F>
py::object elementwise(const double_array& x, F&& f) {
    if (x.ndim() == 0) return py::float_(f(*x.data()));
    double_array y(x.request().shape);
    const double* in = x.data();
    double* out = y.mutable_data();
    for (py::ssize_t i = 0; i < x.size(); ++i) out[i] = f(in[i]);
    return y;
}

py::array_t<double> to_numpy(const std::vector<double>& v) {
    py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
    std::copy(v.begin(), v.end(), a.mutable_data());
    return a;
}

/// A rate over an array of masses: Q, H and whether H > 0, each an array of the masses' shape.
struct rate_results {
    py::array_t<double> flow_rate;
    py::array_t<double> head;
    py::array_t<bool> flowing;
};

/// Whether an argument is an array of values (a NumPy array of at least one dimension, a
/// list or a tuple) rather than one number.
bool is_array_argument(py::handle v) {
    if (py::isinstance<py::array>(v)) return py::reinterpret_borrow<py::array>(v).ndim() > 0;
    return py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v);
}

/// An array of real numbers from an argument (integers or floats; bools, strings, objects and
/// ragged lists are a TypeError naming the argument).
double_array as_real_array(const char* name, py::handle v) {
    py::array a;
    try {
        a = py::module_::import("numpy").attr("asarray")(v);
    } catch (const py::error_already_set&) {
        throw py::type_error(std::string(name) + " must be a real number or an array of real numbers, got " + short_repr(v));
    }
    const char kind = a.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u')
        throw py::type_error(std::string(name) + " must be a real number or an array of real numbers, got an array of dtype " +
                             std::string(py::str(a.dtype())));
    return double_array::ensure(a);
}

/// rate(mass) for a number (a RateResult), or element by element for an array (RateResults).
template <class F>
py::object rate_or_rates(const char* name, const py::object& mass, F&& rate) {
    if (!is_array_argument(mass)) return py::cast(rate(as_double(name, mass)));
    const double_array m = as_real_array(name, mass);
    const std::vector<py::ssize_t> shape(m.shape(), m.shape() + m.ndim());
    rate_results r{py::array_t<double>(shape), py::array_t<double>(shape), py::array_t<bool>(shape)};
    const double* in = m.data();
    double* q = r.flow_rate.mutable_data();
    double* h = r.head.mutable_data();
    bool* f = r.flowing.mutable_data();
    for (py::ssize_t i = 0; i < m.size(); ++i) {
        const flow::rate_result<double> x = rate(in[i]);
        q[i] = x.flow_rate;
        h[i] = x.head;
        f[i] = x.flowing;
    }
    return py::cast(std::move(r));
}

/// grid: None -> 200 points; an int n >= 2 -> n points over [0, T] of a first solve;
/// a sequence -> those times (s), ascending.
/// discharge()'s grid: None (points stays 200), a number of points, or a 1-D sequence of times.
void parse_grid(const py::object& grid, std::optional<std::vector<double>>& times, long& points) {
    if (!grid.is_none()) {
        // a number of points (an int or a NumPy integer), or a one-dimensional sequence of times
        const bool sequence = !is_bool(grid) && !py::isinstance<py::str>(grid) && !py::isinstance<py::bytes>(grid) &&
                              (py::isinstance<py::sequence>(grid) || py::isinstance<py::array>(grid));
        if (!sequence && !(py::hasattr(grid, "__index__") && !is_bool(grid)))
            throw py::type_error("grid must be a number of points (an integer) or a sequence of times (s), got " +
                                 type_name(grid));
        if (!sequence) {
            points = static_cast<long>(as_count("grid", grid, 2, 10'000'000, "[2, 1e7] points, or a sequence of times (s)"));
        } else {
            py::array_t<double, py::array::c_style | py::array::forcecast> a;
            try {
                a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(grid);
            } catch (const py::error_already_set&) {
                a = {};
            }
            if (!a) {
                PyErr_Clear();
                throw py::type_error("grid must be a sequence of times (s), real numbers; got " + short_repr(grid));
            }
            if (a.ndim() != 1)
                raise_invalid("invalid parameter grid: a " + std::to_string(a.ndim()) +
                                  "-dimensional array: valid range is a one-dimensional sequence of times (s)",
                              "grid", py::int_(a.ndim()), "a one-dimensional sequence of times (s)");
            times.emplace(a.data(), a.data() + a.size());
        }
    }
}

struct discharge_out {
    dynamics::discharge_result r;
    double rtol{0};
};

discharge_out run_discharge(const py_scene& sc, const py::object& initial_mass_arg, const std::string& model,
                            const std::string& solver, const py::object& rtol_arg, const py::object& t_max_arg,
                            const py::object& grid, const std::string& start, const closure_arg& closure) {
    const double initial_mass = as_double("initial_mass", initial_mass_arg), rtol = as_double("rtol", rtol_arg);
    std::optional<double> t_max;
    if (!t_max_arg.is_none()) t_max = as_double("t_max", t_max_arg);
    dynamics::discharge_options o;
    o.chosen = model_from(model);
    o.method = solver_from(solver);
    o.from = start_from(start);
    o.rtol = rtol;
    if (t_max) o.t_max = *t_max;
    o.closure = closure_of(sc.s, closure);
    std::optional<std::vector<double>> times;
    long points = 200;
    parse_grid(grid, times, points);
    dynamics::discharge_solver s;
    discharge_out out;
    out.rtol = rtol;
    if (times) {
        o.grid = *times;
        py::gil_scoped_release unlock;
        out.r = s.solve(sc.s, initial_mass, o);
        return out;
    }
    // As `grandis discharge --csv`: a first solve finds the discharge time, a second one
    // puts the points over it with the model the first one chose.
    py::gil_scoped_release unlock;
    auto first = s.solve(sc.s, initial_mass, o);
    const double span = first.discharge_time > 0 ? first.discharge_time : (t_max ? *t_max : 1.0);
    for (long i = 0; i < points; ++i) o.grid.push_back(span * static_cast<double>(i) / static_cast<double>(points - 1));
    if (o.chosen == dynamics::model::automatic) {
        o.chosen = first.used;
        o.rtol = std::max(rtol / 10, 1e-14);  // as model::automatic gives the numerics
    }
    o.method = first.method;
    out.r = s.solve(sc.s, initial_mass, o);
    out.r.model_error_estimate = first.model_error_estimate;
    return out;
}

/// A final-stage variant of the balance (energy/final_stage.hpp), or the paper's, quasi-static
/// or with the inertia, integrated in time through discharge_solver::solve(balance).
discharge_out run_balance_discharge(const py_scene& sc, const py::object& initial_mass_arg, const std::string& variant,
                                    const py::object& parameter_arg, const py::object& transition_arg, bool inertial,
                                    const std::string& solver, const py::object& rtol_arg, const py::object& t_max_arg,
                                    const py::object& grid, const std::string& start, const closure_arg& closure) {
    const double initial_mass = as_double("initial_mass", initial_mass_arg), rtol = as_double("rtol", rtol_arg);
    dynamics::discharge_options o;
    o.method = solver_from(solver);
    o.from = start_from(start);
    o.rtol = rtol;
    std::optional<double> t_max;
    if (!t_max_arg.is_none()) t_max = as_double("t_max", t_max_arg);
    if (t_max) o.t_max = *t_max;
    std::optional<std::vector<double>> times;
    long points = 200;
    parse_grid(grid, times, points);
    const auto cl = closure_of(sc.s, closure);
    const scene<double> s = cl ? flow::with_closure(sc.s, *cl) : sc.s;
    validate(s);
    validate_mass("initial_mass", initial_mass);
    dynamics::discharge_solver::validate_column(s, initial_mass);  // as discharge(): at least one grain
    dynamics::discharge_solver::validate_outflow(s);
    const auto w = cl ? stress::make_walters(s, cl->tan_phi, cl->B) : stress::make_walters(s);
    std::optional<double> parameter;
    if (!parameter_arg.is_none()) parameter = as_double("parameter", parameter_arg);
    dynamics::discharge_solver solver_;
    discharge_out out;
    out.rtol = rtol;
    auto go = [&](const auto& balance) {
        if (times) {
            o.grid = *times;
            py::gil_scoped_release unlock;
            out.r = solver_.solve(balance, initial_mass, o);
            return;
        }
        py::gil_scoped_release unlock;
        const auto first = solver_.solve(balance, initial_mass, o);
        const double span = first.discharge_time > 0 ? first.discharge_time : (t_max ? *t_max : 1.0);
        for (long i = 0; i < points; ++i) o.grid.push_back(span * static_cast<double>(i) / static_cast<double>(points - 1));
        o.method = first.method;
        out.r = solver_.solve(balance, initial_mass, o);
    };
    auto with = [&](const auto& term) {
        if (inertial) go(energy::make_inertial_balance(s, w).plus(term));
        else go(energy::make_quasi_static_balance(s, w).plus(term));
    };
    if (!transition_arg.is_none() && variant != "flat-base")
        throw py::value_error("transition_height belongs to variant 'flat-base'");
    const double a = bulk_density(s) * silo_area(s);
    if (variant == "paper") {
        if (parameter) throw py::value_error("variant 'paper' takes no parameter");
        if (inertial) go(energy::make_inertial_balance(s, w));
        else go(energy::make_quasi_static_balance(s, w));
    } else if (variant == "plug-flow") {
        with(energy::plug_flow_kinetic_loss_term<double>(a, parameter.value_or(1.0)));
    } else if (variant == "granular-temperature") {
        if (!parameter) throw py::value_error("variant 'granular-temperature' needs parameter (theta >= 0)");
        const auto b = energy::make_quasi_static_balance(s, w);
        with(energy::outflow_temperature_term<double>(b.template term<energy::outflow_term<double>>(), *parameter));
    } else if (variant == "flat-base") {
        const double ell = transition_arg.is_none() ? rheology::stagnant_cone_height(s, w)
                                                    : as_double("transition_height", transition_arg);
        with(rheology::flat_base_friction_term<double>(s, parameter.value_or(1.0), ell));
    } else {
        throw py::value_error("variant must be 'paper', 'plug-flow', 'granular-temperature' or 'flat-base', got '" +
                              variant.substr(0, 60) + "'");
    }
    return out;
}

// ---- DEM ---------------------------------------------------------------------------------

/// The float keywords of SiloConfig: the scene's DEM parameters from its table
/// (core/scene_parameters.hpp), then the run's settings.
const std::vector<field<dem::silo_config>>& dem_fields() {
    using C = dem::silo_config;
    static const std::vector<std::string> docs = [] {
        std::vector<std::string> d;
        for (const auto& p : scene_parameters)
            if (p.use & used_by_dem) d.push_back(p.description_text() + ", in " + p.range_text());
        return d;
    }();
    static const std::vector<field<C>> f = [] {
        std::vector<field<C>> v;
        std::size_t k = 0;
        for (const auto& p : scene_parameters) {
            if (!(p.use & used_by_dem)) continue;
            const std::string_view name = p.name;  // a string literal: NUL-terminated
            v.push_back({name.data(), docs[k++].c_str(), [name](C& c) -> double& { return *scene_field(c.physics, name); }});
        }
        const std::vector<field<C>> run = {
            {"polydispersity", "radii uniform in r (1 +- p)", [](C& c) -> double& { return c.polydispersity; }},
            {"dt", "s; 0: from the Rayleigh and Hertz times", [](C& c) -> double& { return c.dt; }},
            {"skin", "Verlet skin (m)", [](C& c) -> double& { return c.skin; }},
            {"pour_speed", "m/s", [](C& c) -> double& { return c.pour_speed; }},
            {"ke_threshold", "J per grain", [](C& c) -> double& { return c.ke_threshold; }},
            {"settle_max_time", "s", [](C& c) -> double& { return c.settle_max_time; }},
            {"sample_interval", "s between series rows", [](C& c) -> double& { return c.sample_interval; }},
            {"t_max", "s of discharge; 0: until emptied or clogged", [](C& c) -> double& { return c.t_max; }},
            {"stall_time", "s", [](C& c) -> double& { return c.stall_time; }},
            {"vtk_every", "s between VTK snapshots (needs out_dir)", [](C& c) -> double& { return c.vtk_every; }},
            {"piston_end_height", "m: a forced discharge ends (piston_down) once the piston's face is this close to the "
                                  "base; 0: off", [](C& c) -> double& { return c.piston_end_height; }},
            {"characteristic_velocity", "m/s: the Hooke law's V (its spring is the secant stiffness of a Hertz impact "
                                        "at V; read with contact_law='hooke' only)",
             [](C& c) -> double& { return c.characteristic_velocity; }},
        };
        v.insert(v.end(), run.begin(), run.end());
        return v;
    }();
    return f;
}

struct py_silo_config {
    dem::silo_config c;
};

/// Integer, boolean and text keywords of SiloConfig (the float ones are dem_fields()).
void apply_dem_extra(dem::silo_config& c, const std::string& key, py::handle v) {
    auto as_bool = [&](const char* name) -> bool {
        if (!py::isinstance<py::bool_>(v)) throw py::type_error(std::string(name) + " must be a bool");
        return v.cast<bool>();
    };
    if (key == "grains") {
        c.grains = static_cast<std::size_t>(as_count("grains", v, 1, 50'000'000, "[1, 5e7]"));
    } else if (key == "seed") {
        c.seed = as_seed("seed", v);
    } else if (key == "threads") {
        c.threads = static_cast<int>(as_count("threads", v, 1, 1024, "[1, 1024]"));
    } else if (key == "smooth_samples") {
        c.smooth_samples = static_cast<int>(as_count("smooth_samples", v, 1, 1'000'000, "[1, 1e6]"));
    } else if (key == "reinsert") {
        c.reinsert = as_bool("reinsert");
    } else if (key == "limit_force") {
        c.limit_force = as_bool("limit_force");
    } else if (key == "energy_balance") {
        c.energy_balance = as_bool("energy_balance");
    } else if (key == "pour") {
        c.pour = as_bool("pour");
    } else if (key == "progress") {
        c.progress = as_bool("progress");
    } else if (key == "contact_law") {
        if (!py::isinstance<py::str>(v)) throw py::type_error("contact_law must be a str, got " + type_name(v));
        const auto law = dem::contact_model_of(v.cast<std::string>());
        if (!law)
            raise_invalid("invalid parameter contact_law = '" + v.cast<std::string>() + "': valid range is one of " +
                              dem::contact_model_names,
                          "contact_law", py::reinterpret_borrow<py::object>(v), dem::contact_model_names);
        c.contact_law = *law;
    } else if (key == "out_dir") {
        if (!py::isinstance<py::str>(v)) throw py::type_error("out_dir must be a str, got " + type_name(v));
        c.out_dir = v.cast<std::string>();
        std::error_code ec;
        if (!c.out_dir.empty() && std::filesystem::exists(c.out_dir, ec) && !std::filesystem::is_directory(c.out_dir, ec))
            raise_invalid("invalid parameter out_dir = '" + c.out_dir + "': valid range is a folder (this is a file)", "out_dir",
                          py::str(c.out_dir), "a folder that exists or can be created, and written");
    } else {
        std::string names;
        for (const auto& f : dem_fields()) names += std::string(f.name) + ", ";
        throw py::type_error("SiloConfig() got an unexpected keyword argument '" + key + "'; the keywords are " + names +
                             "grains, seed, threads, smooth_samples, reinsert, limit_force, energy_balance, pour, progress, contact_law, out_dir");
    }
}

/// A SiloConfig's defaults: dem::silo_config's, without the progress line (a notebook's stderr).
dem::silo_config default_silo_config() {
    dem::silo_config c{};
    c.progress = false;
    return c;
}

/// A validated SiloConfig from keywords (SiloConfig(**kw), and the state of a pickled one).
py_silo_config silo_config_from(const py::dict& kw) {
    py_silo_config p{default_silo_config()};
    std::vector<std::string> rest;
    apply_fields(p.c, dem_fields(), kw, "SiloConfig", &rest);
    for (const auto& key : rest) apply_dem_extra(p.c, key, kw[key.c_str()]);
    validate(p.c.physics);
    return p;
}

/// Every keyword of a SiloConfig with its value: SiloConfig(**silo_config_dict(c)) is c.
py::dict silo_config_dict(const dem::silo_config& c0) {
    auto c = c0;
    py::dict d;
    for (const auto& f : dem_fields()) d[f.name] = f.ref(c);
    d["grains"] = c.grains;
    d["seed"] = c.seed;
    d["threads"] = c.threads;
    d["smooth_samples"] = c.smooth_samples;
    d["reinsert"] = c.reinsert;
    d["limit_force"] = c.limit_force;
    d["energy_balance"] = c.energy_balance;
    d["pour"] = c.pour;
    d["progress"] = c.progress;
    d["contact_law"] = std::string(dem::contact_model_name(c.contact_law));
    d["out_dir"] = c.out_dir;
    return d;
}

/// grandis.SiloConfig(...) with the keywords that differ from the defaults: eval() gives it back.
std::string silo_config_repr(const dem::silo_config& c) {
    const py::dict mine = silo_config_dict(c), defaults = silo_config_dict(default_silo_config());
    std::string out = "grandis.SiloConfig(";
    bool first = true;
    for (auto item : mine) {
        if (item.second.equal(defaults[item.first])) continue;
        out += (first ? "" : ", ") + std::string(py::str(item.first)) + "=" + std::string(py::repr(item.second));
        first = false;
    }
    return out + ")";
}

/// The columns of series.csv: numbers as float arrays, the phase as str.
struct series_table {
    std::vector<std::string> names;
    std::vector<std::vector<double>> numbers;   // per column (empty for text columns)
    std::vector<std::vector<std::string>> text; // per column (empty for number columns)
};

series_table read_series(const std::filesystem::path& path) {
    const csv_table table = csv_read(path.string(), csv_format{true});  // '#' lines are comments
    series_table t;
    t.names = table.header;
    const std::size_t n = t.names.size();
    t.numbers.resize(n);
    t.text.resize(n);
    std::vector<bool> is_text(n, false);
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
        const auto& cells = table.rows[r];
        for (std::size_t col = 0; col < n; ++col) {
            // a column is text when its first row's cell is no number (nan counts as one)
            if (r == 0) is_text[col] = col < cells.size() && !csv_number(cells[col], true);
            if (is_text[col]) {
                t.text[col].push_back(col < cells.size() ? cells[col] : std::string());
            } else {  // a short row's missing cells, and cells that are no number, are nan
                const auto v = col < cells.size() ? csv_number(cells[col], true) : std::nullopt;
                t.numbers[col].push_back(v ? *v : std::numeric_limits<double>::quiet_NaN());
            }
        }
    }
    return t;
}

struct py_dem_result {
    dem::silo_result summary;
    dem::silo_config config;
    py::dict series;  // column name -> NumPy array
    std::string out_dir;
};

py::object series_column(const py_dem_result& r, const std::string& quantity) {
    // The bare quantity name, or the name with its unit appended (t_s, M_kg, Q_kg_s).
    for (const char* suffix : {"", "_s", "_kg", "_kg_s", "_kg/s", "_kg_per_s"}) {
        const std::string key = quantity + suffix;
        if (r.series.contains(key)) return r.series[key.c_str()];
    }
    std::string names;
    for (auto item : r.series) names += (names.empty() ? "" : ", ") + std::string(py::str(item.first));
    throw py::key_error("series has no column for " + quantity + "; its columns are " + names);
}

// The signal that asked a run to stop: set by the handler below, read by the run's observer.
std::atomic<int> grandis_stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void grandis_request_stop(int signo) { grandis_stop_signal.store(signo); }

/// While a DEM run holds the process, SIGINT (Ctrl-C, a notebook's "interrupt") asks it to
/// stop after the current step, as in `grandis dem`; Python's handler is restored after.
/// It is the run's observer too: the stop request is the signal caught.
class stop_on_interrupt final : public dem::run_observer {
public:
    stop_on_interrupt() {
        grandis_stop_signal = 0;
        struct sigaction sa {};
        sa.sa_handler = grandis_request_stop;
        sigemptyset(&sa.sa_mask);
        sa.sa_flags = SA_RESTART;
        installed_ = sigaction(SIGINT, &sa, &previous_) == 0;
    }
    ~stop_on_interrupt() override {
        if (installed_) sigaction(SIGINT, &previous_, nullptr);
        grandis_stop_signal = 0;
    }
    stop_on_interrupt(const stop_on_interrupt&) = delete;
    stop_on_interrupt& operator=(const stop_on_interrupt&) = delete;
    int stop_requested() override { return grandis_stop_signal.load(); }
    /// SiloConfig(progress=True): a plain progress line on stderr per report.
    void progress(const dem::run_progress& p) override {
        if (p.done) return;
        const std::string phase(p.phase);
        const std::string eta = p.eta_seconds >= 0 ? std::to_string(static_cast<long>(p.eta_seconds)) + " s" : "?";
        std::fprintf(stderr, "grandis dem: t=%.4f s phase=%s grains=%zu discharged=%.1f%% speed=%.3g particle-steps/s ETA=%s\n",
                     p.time, phase.c_str(), p.grains, p.discharged_percent, p.particle_steps_per_second, eta.c_str());
    }

private:
    struct sigaction previous_ {};
    bool installed_{false};
};

py_dem_result run_dem(const py_silo_config& pc) {
    dem::silo_config c = pc.c;
    std::filesystem::path dir = c.out_dir;
    bool temporary = false;
    if (c.out_dir.empty()) {  // the series is read back from series.csv in a private folder
        static std::atomic<unsigned> counter{0};
        dir = std::filesystem::temp_directory_path() /
              ("grandis-py-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
        std::filesystem::remove_all(dir);
        std::filesystem::create_directories(dir);
        c.out_dir = dir.string();
        temporary = true;
    }
    if (!temporary) {  // the run writes there: a folder that cannot be made or written is named
        std::error_code ec, ignored;
        std::filesystem::create_directories(dir, ec);
        const std::filesystem::path probe = dir / ".grandis-write-probe";
        bool writable = !ec && std::filesystem::is_directory(dir, ignored);
        if (writable) {
            std::ofstream f(probe);
            writable = static_cast<bool>(f << "probe\n") && static_cast<bool>(f.flush());
        }
        std::filesystem::remove(probe, ignored);
        if (!writable) {
            std::string why = "a folder that exists or can be created, and written";
            std::string message = "invalid parameter out_dir = '" + c.out_dir + "': valid range is " + why;
            if (ec) (message += ": ") += ec.message();
            raise_invalid(message, "out_dir", py::str(c.out_dir), why);
        }
    }
    py_dem_result out;
    out.config = pc.c;
    series_table table;
    try {
        py::gil_scoped_release unlock;
        dem::silo_simulation sim(c);
        stop_on_interrupt interrupt;
        sim.set_observer(&interrupt);
        out.summary = sim.run();
        table = read_series(dir / "series.csv");
    } catch (...) {
        if (temporary) {
            std::error_code ec;
            std::filesystem::remove_all(dir, ec);
        }
        throw;
    }
    if (temporary) {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
        out.summary.checkpoint.clear();  // it was in the removed folder
    } else {
        out.out_dir = c.out_dir;
    }
    for (std::size_t k = 0; k < table.names.size(); ++k) {
        if (!table.text[k].empty() || table.numbers[k].empty())
            out.series[table.names[k].c_str()] = py::module_::import("numpy").attr("array")(table.text[k]);
        else
            out.series[table.names[k].c_str()] = to_numpy(table.numbers[k]);
    }
    return out;
}

// Q(M) of one window as a dict of arrays.
py::dict rates_dict(const std::vector<grandis::analysis::windowed_rate>& r) {
    double_array t(static_cast<py::ssize_t>(r.size())), mass(static_cast<py::ssize_t>(r.size())),
        q(static_cast<py::ssize_t>(r.size())), se(static_cast<py::ssize_t>(r.size()));
    for (std::size_t i = 0; i < r.size(); ++i) {
        t.mutable_at(i) = r[i].time;
        mass.mutable_at(i) = r[i].mass;
        q.mutable_at(i) = r[i].flow_rate;
        se.mutable_at(i) = r[i].standard_error;
    }
    py::dict d;
    d["time"] = t;
    d["mass"] = mass;
    d["flow_rate"] = q;
    d["standard_error"] = se;
    return d;
}

// ---- the study (study/) ---------------------------------------------------------------

// A JSON text (an object) as Python's json module reads it.
py::object json_loads(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// A point's CSV as a dict: column -> NumPy array ("nan" where the energy tally was off).
py::dict csv_columns(const study::point_file& p) {
    const auto table = p.table();
    py::dict out;
    for (std::size_t c = 0; c < table.header.size(); ++c) {
        std::vector<double> v;
        v.reserve(table.rows.size());
        for (const auto& row : table.rows) {
            const auto x = c < row.size() ? csv_number(row[c], true) : std::nullopt;
            if (!x) throw study::damaged_point(p.csv_path.string(), "line " + std::to_string(table.lines[v.size()]) + ", column " +
                                                                        table.header[c] + ": not a number");
            v.push_back(*x);
        }
        out[table.header[c].c_str()] = to_numpy(v);
    }
    return out;
}

// The finished points of a study folder, each checked by the one reader (study::read_point).
py::list read_study_points(const std::string& study_dir) {
    std::error_code ec;
    if (!std::filesystem::is_directory(std::filesystem::path(study_dir) / "points", ec))
        raise_invalid("invalid parameter study_dir = '" + study_dir + "': valid range is a study folder (with points/)", "study_dir",
                      py::str(study_dir), "a study folder (with points/)");
    py::list out;
    for (const auto& f : study::point_paths(study_dir)) {
        if (!study::is_point_text(study::read_file(f))) continue;  // a stray JSON file
        study::point_file p;
        try {
            p = study::read_point(f);
        } catch (const study::damaged_point& e) {
            raise_invalid("invalid parameter study_dir = '" + study_dir + "': " + e.what(), "study_dir", py::str(e.path()),
                          "intact, sealed points (grandis study runs a damaged one again)");
        }
        py::dict d;
        d["id"] = p.string("id").value_or("");
        d["json_path"] = p.json_path.string();
        d["csv_path"] = p.csv_path.string();
        d["json"] = json_loads(p.body + "}");
        d["series"] = csv_columns(p);
        out.append(d);
    }
    return out;
}

py::dict interval_dict(const study::interval& v) {
    py::dict d;
    d["value"] = v.value;
    d["lower"] = v.lower;
    d["upper"] = v.upper;
    return d;
}

py::dict replicate_dict(const analysis::replicate_summary& r) {
    py::dict d;
    d["count"] = r.count;
    d["mean"] = r.mean;
    d["standard_deviation"] = r.standard_deviation;
    d["mean_lower"] = r.mean_lower;
    d["mean_upper"] = r.mean_upper;
    d["prediction_lower"] = r.prediction_lower;
    d["prediction_upper"] = r.prediction_upper;
    return d;
}

py::object ratio_object(const std::optional<analysis::ratio_interval>& r) {
    if (!r) return py::none();
    py::dict d;
    d["value"] = r->value;
    d["lower"] = r->lower;
    d["upper"] = r->upper;
    return d;
}

py::dict exponent_dict(const study::exponent_row& e) {
    py::dict d;
    d["figure"] = e.figure;
    d["quantity"] = e.quantity;
    d["outcome"] = std::string(analysis::name(e.fit.outcome));
    d["points"] = e.points;
    if (e.fit.estimates) {
        d["exponent"] = e.fit.estimates->exponent.value;
        d["lower"] = e.fit.estimates->exponent.lower;
        d["upper"] = e.fit.estimates->exponent.upper;
        d["prefactor"] = e.fit.estimates->prefactor.value;
    } else {
        for (const char* k : {"exponent", "lower", "upper", "prefactor"}) d[k] = py::none();
    }
    d["curvature_p_value"] = e.curvature.curvature ? py::object(py::float_(e.curvature.p_value)) : py::object(py::none());
    d["paper_dem_exponent"] = e.paper_dem;
    d["theory_exponent"] = e.theory;
    return d;
}

// A study's report as dicts and arrays (study::make_report), its files written where asked.
py::dict run_study_report(const std::string& study_dir, const std::optional<std::string>& out_dir,
                          const std::optional<std::string>& twin, const std::string& reference, const py::object& window,
                          const py::object& skip, const py::object& plateau_fraction, const py::object& window_spread,
                          const py::object& min_windows, const py::object& sweep_pressure, const py::object& high_pressure,
                          const py::object& low_pressure) {
    study::report_settings rs;
    rs.reference = reference;
    rs.window = as_double("window", window);
    rs.skip = as_double("skip", skip);
    rs.plateau_fraction = as_double("plateau_fraction", plateau_fraction);
    rs.window_spread = as_double("window_spread", window_spread);
    rs.min_windows = static_cast<int>(as_count("min_windows", min_windows, 0, 1'000'000, "[0, 1e6]"));
    rs.sweep_pressure = as_double("sweep_pressure", sweep_pressure);
    rs.high_pressure = as_double("high_pressure", high_pressure);
    rs.low_pressure = as_double("low_pressure", low_pressure);
    auto check = [](const char* name, double v, bool ok, const std::string& range) {
        if (!ok) raise_invalid("invalid parameter " + std::string(name) + " = " + shortest_text(v) + ": valid range is " + range, name,
                               py::float_(v), range);
    };
    check("window", rs.window, rs.window > 0 && std::isfinite(rs.window), "(0, inf) s");
    check("skip", rs.skip, rs.skip >= 0 && std::isfinite(rs.skip), "[0, inf) s");
    check("plateau_fraction", rs.plateau_fraction, rs.plateau_fraction >= 0 && rs.plateau_fraction < 1, "[0, 1)");
    check("window_spread", rs.window_spread, rs.window_spread >= 0 && rs.window_spread < 1, "[0, 1)");
    for (auto [name, v] : {std::pair{"sweep_pressure", rs.sweep_pressure}, {"high_pressure", rs.high_pressure}, {"low_pressure", rs.low_pressure}})
        check(name, v, v > 0 && std::isfinite(v), "(0, inf) Pa");
    std::optional<study::study_report> twin_report;
    std::optional<study::study_report> rep;
    std::optional<study::twin_comparison> cmp;
    try {
        py::gil_scoped_release unlock;
        if (twin) twin_report.emplace(study::make_report(*twin, rs));
        rep.emplace(study::make_report(study_dir, rs));
        if (twin_report) cmp.emplace(study::compare_twin(*rep, *twin_report));
        if (out_dir) study::write_report_files(*rep, *out_dir, cmp ? &*cmp : nullptr, twin ? *twin : std::string());
    } catch (const study::report_error& e) {
        const std::string parameter = e.setting() == "study" ? (twin_report || !twin ? "study_dir" : "twin")
                                      : e.setting() == "out" ? "out_dir" : e.setting();
        raise_invalid("invalid parameter " + parameter + ": " + e.what(), parameter, py::none(), e.what());
    }
    const auto& r = *rep;
    py::dict out;
    out["study_dir"] = r.study_dir;
    py::dict qf = interval_dict(r.q_free);
    qf["seeds"] = r.free_reference.size();
    out["Q_free"] = qf;
    py::list points;
    for (const auto& p : *r.points) {
        py::dict d;
        d["id"] = p.id;
        d["geometry"] = p.geometry;
        d["outcome"] = p.outcome;
        d["seed"] = p.seed;
        d["P"] = p.pressure;
        d["M0"] = p.initial_mass;
        d["source"] = p.source;
        d["window"] = p.window;
        d["Q_ini"] = interval_dict(p.q_ini);
        d["Q_end"] = interval_dict(p.q_end);
        d["Q_mean"] = interval_dict(p.mean_rate);
        d["M_decay"] = p.fit.estimates && p.source == "exponential" ? py::object(py::float_(p.fit.estimates->decay_mass.value)) : py::object(py::none());
        d["Q_fast3"] = p.q_fast3;
        d["Q_end_over_Q_fast3"] = p.extrapolation;
        d["theory_Q_ini"] = p.theory_ini;
        d["theory_Q_end"] = p.pressure > 0 ? py::object(py::float_(p.theory_end)) : py::object(py::none());
        d["empirical_Q_end"] = p.pressure > 0 ? py::object(py::float_(p.theory_empirical)) : py::object(py::none());
        std::vector<double> t, M, Q;
        for (const auto& w : p.rates) {
            t.push_back(w.time);
            M.push_back(w.mass);
            Q.push_back(w.flow_rate);
        }
        py::dict rates;
        rates["t"] = to_numpy(t);
        rates["M"] = to_numpy(M);
        rates["Q"] = to_numpy(Q);
        d["rates"] = rates;
        points.append(d);
    }
    out["points"] = points;
    py::list scenes;
    for (const auto& g : r.scenes) {
        py::dict d;
        d["geometry"] = g.geometry;
        d["P"] = g.pressure;
        py::list ids;
        for (const auto* p : g.seeds) ids.append(p->id);
        d["points"] = ids;
        d["fitted"] = g.fitted;
        d["Q_ini"] = replicate_dict(g.q_ini);
        d["Q_end"] = replicate_dict(g.q_end);
        d["M_decay"] = replicate_dict(g.decay_mass);
        d["Q_fast3"] = replicate_dict(g.q_fast3);
        d["Q_end_over_Q_fast3"] = replicate_dict(g.extrapolation);
        scenes.append(d);
    }
    out["scenes"] = scenes;
    py::list exponents;
    for (const auto& e : r.exponents) exponents.append(exponent_dict(e));
    out["exponents"] = exponents;
    py::list left_out;
    for (const auto& l : r.left_out) left_out.append(l);
    out["left_out"] = left_out;
    py::list clogs;
    for (const auto& c : r.clogs) {
        py::dict d;
        d["id"] = c.id;
        d["geometry"] = c.geometry;
        d["P"] = c.pressure;
        d["discharged_fraction"] = c.discharged_fraction;
        clogs.append(d);
    }
    out["clogged"] = clogs;
    out["fits"] = json_loads(r.fits.str());
    if (cmp) {
        py::dict t;
        t["study_dir"] = *twin;
        py::list ts;
        for (const auto& sc : cmp->scenes) {
            py::dict d;
            d["geometry"] = sc.mine->geometry;
            d["P"] = sc.mine->pressure;
            d["seeds"] = py::make_tuple(sc.mine->seeds.size(), sc.twin->seeds.size());
            d["Q_ini"] = ratio_object(sc.q_ini);
            d["Q_end"] = ratio_object(sc.q_end);
            d["M_decay"] = ratio_object(sc.decay_mass);
            d["Q_fast3"] = ratio_object(sc.q_fast3);
            ts.append(d);
        }
        t["scenes"] = ts;
        py::list te;
        for (const auto& e : cmp->exponents) {
            py::dict d;
            d["figure"] = e.mine->figure;
            d["quantity"] = e.mine->quantity;
            d["this"] = exponent_dict(*e.mine);
            d["twin"] = exponent_dict(*e.twin);
            d["difference"] = e.difference ? py::object(interval_dict(*e.difference)) : py::object(py::none());
            te.append(d);
        }
        t["exponents"] = te;
        out["twin"] = t;
    } else {
        out["twin"] = py::none();
    }
    return out;
}

// A study run from Python: SIGINT (Ctrl-C) asks every running point and column to stop
// with its checkpoint, as SIGINT does to `grandis study`; what the run says is kept, not printed.
class study_interrupt final : public study::study_observer {
public:
    int stop_requested() override { return interrupt_.stop_requested(); }
    void failed(const study::task& t) override { failed_.emplace_back(t.id, t.message); }
    void note(const std::string& m) override { notes_.push_back(m); }
    std::vector<std::pair<std::string, std::string>> failed_;
    std::vector<std::string> notes_;

private:
    stop_on_interrupt interrupt_;  // installs the SIGINT handler for the run, restores Python's after
};

py::dict run_study_file(const std::string& study_file, const std::string& out_dir, const py::object& jobs_arg,
                        const py::object& threads_arg, const py::object& checkpoint_wall_arg, const py::object& max_rows_arg) {
    study::study_options o;
    o.jobs = static_cast<int>(as_count("jobs", jobs_arg, 1, 256, "[1, 256]"));
    o.threads = static_cast<int>(as_count("threads", threads_arg, 1, 1024, "[1, 1024]"));
    o.checkpoint_wall = as_double("checkpoint_wall", checkpoint_wall_arg);
    if (!(o.checkpoint_wall > 0 && std::isfinite(o.checkpoint_wall)))
        raise_invalid("invalid parameter checkpoint_wall = " + shortest_text(o.checkpoint_wall) + ": valid range is (0, inf) s",
                      "checkpoint_wall", py::float_(o.checkpoint_wall), "(0, inf) s");
    o.max_rows = static_cast<std::size_t>(as_count("max_rows", max_rows_arg, 10, 2147483647LL, "[10, 2^31)"));
    o.progress_every = 1e300;  // no progress calls but the last
    study::study_summary s;
    std::vector<std::pair<std::string, std::string>> failed;
    std::vector<std::string> notes;
    try {
        std::optional<study::study_run> run;
        run.emplace(study::parse_study_file(study_file), std::filesystem::path(out_dir), o);
        std::error_code ec;
        std::filesystem::create_directories(out_dir, ec);
        if (!std::filesystem::is_directory(out_dir, ec))
            raise_invalid("invalid parameter out_dir = '" + out_dir + "': valid range is a folder that exists or can be created",
                          "out_dir", py::str(out_dir), "a folder that exists or can be created");
        py::gil_scoped_release unlock;
        study_interrupt observer;
        s = run->run(observer);
        failed = observer.failed_;
        notes = observer.notes_;
    } catch (const study::study_file_error& e) {
        raise_invalid(std::string("invalid parameter study_file: ") + e.what(), "study_file", py::str(e.file()), e.what());
    } catch (const study::study_busy& e) {
        throw std::runtime_error(e.what());
    }
    py::dict d;
    d["points"] = s.points;
    d["ran"] = s.ran;
    d["skipped"] = s.skipped;
    d["rerun_damaged"] = s.rerun_damaged;
    d["failed"] = s.failed;
    d["columns_built"] = s.columns_built;
    d["left"] = s.left;
    d["interrupted"] = s.stop_signal != 0;
    d["wall_time_s"] = s.wall_time;
    py::list f;
    for (const auto& [id, why] : failed) f.append(py::make_tuple(id, why));
    d["failures"] = f;
    py::list n;
    for (const auto& x : notes) n.append(x);
    d["notes"] = n;
    return d;
}

} // namespace

PYBIND11_MODULE(_grandis, m) {
    m.doc() = "grandis: the work-energy theory of forced silo discharge (Pugnaloni, Madrid, Darias, "
              "arXiv:2509.04368): closed forms, the discharge M(t), a DEM silo and fits. SI units.";
    m.attr("__version__") = GRANDIS_VERSION_STRING;  // include/grandis/core/version.hpp, as the project's

    invalid_parameter_type = PyErr_NewExceptionWithDoc(
        "grandis.InvalidParameter",
        "An input outside its valid range; .parameter names it, .value and .valid_range say why.", PyExc_ValueError,
        nullptr);
    model_breakdown_type = PyErr_NewExceptionWithDoc(
        "grandis.ModelBreakdown", "The model has no real solution where a value was asked for.", PyExc_RuntimeError,
        nullptr);
    solver_failure_type = PyErr_NewExceptionWithDoc(
        "grandis.SolverFailure", "A solver could not finish on accepted input; the message says what to try.",
        PyExc_RuntimeError, nullptr);
    m.add_object("InvalidParameter", py::handle(invalid_parameter_type));
    m.add_object("ModelBreakdown", py::handle(model_breakdown_type));
    m.add_object("SolverFailure", py::handle(solver_failure_type));
    py::register_exception_translator(&translate);

    // ---- Scene ---------------------------------------------------------------------------
    std::string scene_doc =
        "A silo scene. Every keyword is optional (defaults: the paper's reference scene) and the\n"
        "scene is validated at once: a value outside its range raises InvalidParameter (a\n"
        "ValueError) naming the field. The attributes are read-only; replace(**kw) gives a copy\n"
        "with some fields changed.\n\nKeywords (default):\n";
    {
        scene<double> d{};
        for (const auto& f : scene_fields()) {
            std::ostringstream os;
            os << "  " << f.name << " = " << f.ref(d) << ": " << f.doc << "\n";
            scene_doc += os.str();
        }
    }
    auto scene_cls = py::class_<py_scene>(m, "Scene", scene_doc.c_str());
    scene_cls.def(py::init([](const py::kwargs& kw) { return scene_from(kw, "Scene"); }))
        .def(
            "replace",
            [](const py_scene& self, const py::kwargs& kw) {
                py_scene p = self;
                apply_fields(p.s, scene_fields(), kw, "replace");
                validate(p.s);
                return p;
            },
            "A copy with the given fields changed (validated).")
        .def("__repr__", [](const py_scene& self) { return scene_repr(self.s); })
        .def("as_dict", [](const py_scene& self) { return scene_dict(self.s); },
             "The keywords and their values: Scene(**s.as_dict()) == s.")
        // Equal when every field is; hashable as it is immutable.
        .def("__eq__", [](const py_scene& a, const py::object& b) -> py::object {
            if (!py::isinstance<py_scene>(b)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
            return py::bool_(same_scene(a.s, b.cast<const py_scene&>().s));
        })
        .def("__hash__", [](const py_scene& self) { return py::hash(py::tuple(scene_dict(self.s).attr("values")())); })
        // Pickled as its keywords (multiprocessing sends scenes to workers this way).
        .def(py::pickle([](const py_scene& self) { return scene_dict(self.s); },
                        [](const py::dict& state) { return scene_from(state, "Scene"); }))
        .def_property_readonly("bulk_density", [](const py_scene& p) { return bulk_density(p.s); },
                               "rho_b = rho phi (kg/m^3)")
        .def_property_readonly("outlet_density", [](const py_scene& p) { return outlet_density(p.s); },
                               "rho_o (kg/m^3)")
        .def_property_readonly("effective_orifice_diameter",
                               [](const py_scene& p) { return effective_orifice_diameter(p.s); }, "D_e = D_o - k d (m)")
        .def_property_readonly("silo_area", [](const py_scene& p) { return silo_area(p.s); }, "A_s (m^2)")
        .def_property_readonly("orifice_area", [](const py_scene& p) { return orifice_area(p.s); },
                               "A_o with D_e (m^2)")
        .def_property_readonly("piston_pressure", [](const py_scene& p) { return piston_pressure(p.s); },
                               "P = g M_p / A_s (Pa)")
        .def_property_readonly("grain_mass", [](const py_scene& p) { return grain_mass(p.s); }, "kg")
        .def(
            "column_height",
            [](const py_scene& p, const py::object& mass_arg) {
                const double mass = as_double("mass", mass_arg);
                validate_mass("mass", mass);
                return column_height(p.s, mass);
            },
            py::arg("mass"), "z = M / (rho_b A_s) (m), Eq. (equiv)")
        .def(
            "with_piston_pressure",
            [](const py_scene& p, const py::object& pressure_arg) {
                const double pressure = as_double("pressure", pressure_arg);
                detail::require_non_negative("pressure", pressure, "Pa");
                py_scene q{with_piston_pressure(p.s, pressure)};
                validate(q.s);
                return q;
            },
            py::arg("pressure"), "A copy whose piston mass gives P = pressure (Pa).");
    for (const auto& f : scene_fields()) {
        auto ref = f.ref;
        scene_cls.def_property_readonly(
            f.name, [ref](const py_scene& p) { auto s = p.s; return ref(s); }, f.doc);
    }

    // ---- closures and results ------------------------------------------------------------
    py::class_<flow::closure<double>>(m, "Closure",
                                      "The constants that close Eq. (diff): tan_phi, B, mu_o, alpha, beta, gamma.")
        .def(py::init([](const py::object& tan_phi, const py::object& B, const py::object& mu_o, const py::object& alpha,
                         const py::object& beta, const py::object& gamma) {
                 return flow::closure<double>{as_double("tan_phi", tan_phi), as_double("B", B), as_double("mu_o", mu_o),
                                              as_double("alpha", alpha), as_double("beta", beta), as_double("gamma", gamma)};
             }),
             py::kw_only(), py::arg("tan_phi"), py::arg("B"), py::arg("mu_o"), py::arg("alpha"), py::arg("beta"),
             py::arg("gamma"))
        .def_static(
            "from_scene", [](const py_scene& p) { return flow::closure_from_scene(p.s); }, py::arg("scene"),
            "Jenike's rule and Eq. (eq-B) from the scene's constants.")
        .def_static(
            "hagen",
            [](const py::object& mu_o, const py::object& beta) {
                return flow::hagen_closure(as_double("mu_o", mu_o), as_double("beta", beta));
            },
            py::arg("mu_o"), py::arg("beta"),
                    "tan_phi = mu_o, B = 1/4, alpha = 1/(2 mu_o), gamma = (1 - beta)/mu_o: Q_ini is Hagen's rate.")
        .def_readonly("tan_phi", &flow::closure<double>::tan_phi)
        .def_readonly("B", &flow::closure<double>::B)
        .def_readonly("mu_o", &flow::closure<double>::mu_o)
        .def_readonly("alpha", &flow::closure<double>::alpha)
        .def_readonly("beta", &flow::closure<double>::beta)
        .def_readonly("gamma", &flow::closure<double>::gamma)
        .def("__eq__", [](const flow::closure<double>& a, const py::object& other) -> py::object {
            if (!py::isinstance<flow::closure<double>>(other)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
            const auto& b = other.cast<const flow::closure<double>&>();
            return py::bool_(a.tan_phi == b.tan_phi && a.B == b.B && a.mu_o == b.mu_o && a.alpha == b.alpha &&
                             a.beta == b.beta && a.gamma == b.gamma);
        })
        .def("__hash__", [](const flow::closure<double>& c) {
            return py::hash(py::make_tuple(c.tan_phi, c.B, c.mu_o, c.alpha, c.beta, c.gamma));
        })
        .def("__repr__", [](const flow::closure<double>& c) {
            auto r = [](double x) { return std::string(py::repr(py::float_(x))); };
            return "grandis.Closure(tan_phi=" + r(c.tan_phi) + ", B=" + r(c.B) + ", mu_o=" + r(c.mu_o) +
                   ", alpha=" + r(c.alpha) + ", beta=" + r(c.beta) + ", gamma=" + r(c.gamma) + ")";
        })
        .def(py::pickle(
            [](const flow::closure<double>& c) { return py::make_tuple(c.tan_phi, c.B, c.mu_o, c.alpha, c.beta, c.gamma); },
            [](const py::tuple& t) {
                if (t.size() != 6) throw py::value_error("Closure: a pickled state of 6 numbers");
                return flow::closure<double>{t[0].cast<double>(), t[1].cast<double>(), t[2].cast<double>(),
                                             t[3].cast<double>(), t[4].cast<double>(), t[5].cast<double>()};
            }));

    py::class_<flow::rate_result<double>>(m, "RateResult", "Q (kg/s), the head H (m) under the root, and whether H > 0.")
        .def_readonly("flow_rate", &flow::rate_result<double>::flow_rate)
        .def_readonly("head", &flow::rate_result<double>::head)
        .def_readonly("flowing", &flow::rate_result<double>::flowing)
        .def_property_readonly("arrested", [](const flow::rate_result<double>& r) { return !r.flowing; })
        .def("__float__", [](const flow::rate_result<double>& r) { return r.flow_rate; })
        .def("__repr__", [](const flow::rate_result<double>& r) {
            std::ostringstream os;
            os.precision(17);
            os << "grandis.RateResult(flow_rate=" << r.flow_rate << ", head=" << r.head
               << ", flowing=" << (r.flowing ? "True" : "False") << ")";
            return os.str();
        })
        .def(py::pickle([](const flow::rate_result<double>& r) { return py::make_tuple(r.flow_rate, r.head, r.flowing); },
                        [](const py::tuple& t) {
                            if (t.size() != 3) throw py::value_error("RateResult: a pickled state of 3 values");
                            return flow::rate_result<double>{t[0].cast<double>(), t[1].cast<double>(), t[2].cast<bool>()};
                        }));

    py::class_<rate_results>(m, "RateResults",
                             "A rate over an array of masses: arrays flow_rate (kg/s), head (m) and flowing of the masses'\n"
                             "shape, element by element the RateResult of each mass; np.asarray(r) is flow_rate.")
        .def_readonly("flow_rate", &rate_results::flow_rate, "Q (kg/s); 0 where arrested")
        .def_readonly("head", &rate_results::head, "H (m), the bracket under the square root")
        .def_readonly("flowing", &rate_results::flowing, "H > 0 (bool array)")
        .def_property_readonly("arrested", [](const rate_results& r) {
            return py::module_::import("numpy").attr("logical_not")(r.flowing); }, "H <= 0 (bool array)")
        .def_property_readonly("shape", [](const rate_results& r) { return r.flow_rate.attr("shape"); })
        .def("__len__", [](const rate_results& r) { return r.flow_rate.shape(0); })
        .def("__array__", [](const rate_results& r, const py::object& dtype) {
                 return dtype.is_none() ? py::object(r.flow_rate) : r.flow_rate.attr("astype")(dtype);
             },
             py::arg("dtype") = py::none())
        .def("__getitem__", [](const rate_results& r, const py::object& index) -> py::object {
            py::object q = r.flow_rate[index], h = r.head[index], f = r.flowing[index];
            if (is_array_argument(q))
                return py::cast(rate_results{py::array_t<double>(q), py::array_t<double>(h), py::array_t<bool>(f)});
            return py::cast(flow::rate_result<double>{q.cast<double>(), h.cast<double>(), f.cast<bool>()});
        }, py::arg("index"), "r[i]: the RateResult of one mass; r[a:b] or r[mask]: RateResults")
        .def("__repr__", [](const rate_results& r) {
            return "grandis.RateResults(flow_rate=" + std::string(py::repr(r.flow_rate)) + ", head=" +
                   std::string(py::repr(r.head)) + ", flowing=" + std::string(py::repr(r.flowing)) + ")";
        })
        .def(py::pickle([](const rate_results& r) { return py::make_tuple(r.flow_rate, r.head, r.flowing); },
                        [](const py::tuple& t) {
                            if (t.size() != 3) throw py::value_error("RateResults: a pickled state of 3 arrays");
                            return rate_results{t[0].cast<py::array_t<double>>(), t[1].cast<py::array_t<double>>(),
                                                t[2].cast<py::array_t<bool>>()};
                        }));

    py::class_<flow::empirical_result<double>>(m, "EmpiricalResult",
                                               "Eq. (eq:scaling) and the validity range the paper states for it.")
        .def_readonly("flow_rate", &flow::empirical_result<double>::flow_rate)
        .def_readonly("within_validity", &flow::empirical_result<double>::within_validity)
        .def_readonly("silo_narrow_enough", &flow::empirical_result<double>::silo_narrow_enough)
        .def_readonly("pressure_high_enough", &flow::empirical_result<double>::pressure_high_enough)
        .def("__float__", [](const flow::empirical_result<double>& r) { return r.flow_rate; });

    // ---- closed forms --------------------------------------------------------------------
    m.def(
        "beverloo_rate", [](const py_scene& p) { return flow::beverloo_rate(p.s); }, py::arg("scene"),
        "Beverloo: C rho_b sqrt(g) (D_o - k d)^{5/2} (kg/s).");
    m.def(
        "hagen_rate", [](const py_scene& p) { return flow::hagen_rate(p.s); }, py::arg("scene"),
        "Hagen, Eq. (eq-q-asint2): (pi sqrt2/4) rho_o sqrt(g) D_e^{5/2} (kg/s).");
    m.def(
        "initial_rate",
        [](const py_scene& p, const py::object& mass, const closure_arg& c) {
            const auto cl = resolved_closure(p.s, c);
            return rate_or_rates("mass", mass, [&](double x) { return flow::initial_rate(p.s, x, cl); });
        },
        py::arg("scene"), py::arg("mass"), py::arg("closure") = py::none(),
        "Q_ini, the tall-column rate at mass M, Eq. (eq-q-asint-inf): a RateResult, or RateResults for an\n"
        "array of masses. closure: None/'walters', 'hagen' or a Closure.");
    m.def(
        "final_rate",
        [](const py_scene& p, const closure_arg& c) { return flow::final_rate(p.s, resolved_closure(p.s, c)); },
        py::arg("scene"), py::arg("closure") = py::none(), "Q_end, Eq. (eq-q-inf).");
    m.def(
        "final_rate_reduced", [](const py_scene& p) { return flow::final_rate_reduced(p.s); }, py::arg("scene"),
        "Q_end, reduced form Eq. (eq-q-0) (valid under rho_o = rho_b/2, mu_o alpha = 1/2, mu_o gamma = 1 - beta).");
    m.def(
        "final_rate_empirical", [](const py_scene& p) { return flow::final_rate_empirical(p.s); }, py::arg("scene"),
        "Q_end = chi sqrt(rho_b P) D_e^3 / D_s, Eq. (eq:scaling), with its validity range.");
    m.def("peng_linear_rate", py::vectorize(&flow::peng_linear_rate<double>), py::arg("free_rate"),
          py::arg("pressure_coefficient"), py::arg("pressure"),
          "Peng et al. (2021): Q = Q_free + a P (kg/s); NumPy arrays broadcast.");
    m.def(
        "quasi_static_rate",
        [](const py_scene& p, const py::object& mass, const closure_arg& c) {
            const auto cl = closure_of(p.s, c);
            const auto model = cl ? flow::make_quasi_static_model(p.s, *cl) : flow::quasi_static_model<double>(p.s);
            return rate_or_rates("mass", mass, [&](double x) { return model.rate(x); });
        },
        py::arg("scene"), py::arg("mass"), py::arg("closure") = py::none(),
        "Q(M) of Eq. (diff): a RateResult, or RateResults for an array of masses; .flowing is False (and\n"
        "Q = 0) where the column arrests (H <= 0).");
    m.def(
        "quasi_static_rates",
        [](const py_scene& p, py::array_t<double, py::array::c_style | py::array::forcecast> masses,
           const closure_arg& c) {
            const auto cl = closure_of(p.s, c);
            const auto model = cl ? flow::make_quasi_static_model(p.s, *cl) : flow::quasi_static_model<double>(p.s);
            py::array_t<double> q(masses.request().shape);
            const double* in = masses.data();
            double* out = q.mutable_data();
            for (py::ssize_t i = 0; i < masses.size(); ++i) out[i] = model.rate(in[i]).flow_rate;
            return q;
        },
        py::arg("scene"), py::arg("masses"), py::arg("closure") = py::none(),
        "Q(M) of Eq. (diff) over an array of masses (kg/s; 0 where arrested).");
    m.def(
        "orifice_plate_factor", [](const py_scene& p) { return flow::orifice_plate_factor(p.s); }, py::arg("scene"),
        "1/sqrt(1 - (rho_o A_o / (2 rho_b A_s))^2): the orifice-plate correction of Eq. (diff).");

    py::class_<stress::walters_model<double>>(m, "Walters",
                                              "Walters' stresses in the column, Eqs. (eq-walters2, eq-walters3).")
        .def_readonly("tan_phi", &stress::walters_model<double>::tan_phi)
        .def_readonly("B", &stress::walters_model<double>::B)
        .def_readonly("stress_ratio", &stress::walters_model<double>::stress_ratio)
        .def_readonly("piston_pressure", &stress::walters_model<double>::piston_pressure)
        .def("sigma_zz", [](const stress::walters_model<double>& w, const double_array& x) {
                 return elementwise(x, [&w](double v) { return stress::sigma_zz(w, v); });
             },
             py::arg("depth"), "sigma_zz at depth h below the piston (Pa), Eq. (eq-walters2)")
        .def("sigma_rr", [](const stress::walters_model<double>& w, const double_array& x) {
                 return elementwise(x, [&w](double v) { return stress::sigma_rr(w, v); });
             },
             py::arg("depth"), "sigma_rr at depth h (Pa), Eq. (eq-waltersrr)")
        .def("base_sigma_zz", [](const stress::walters_model<double>& w, const double_array& x) {
                 return elementwise(x, [&w](double v) { return stress::base_sigma_zz(w, v); });
             },
             py::arg("column_height"), "sigma_zz at the base of a column of height z (Pa)")
        .def("mean_sigma_rr", [](const stress::walters_model<double>& w, const double_array& x) {
                 return elementwise(x, [&w](double v) { return stress::mean_sigma_rr(w, v); });
             },
             py::arg("column_height"), "column mean of sigma_rr over a column of height z (Pa), Eq. (eq-walters3)");
    m.def(
        "walters",
        [](const py_scene& p, const closure_arg& c) {
            const auto cl = closure_of(p.s, c);
            return cl ? stress::make_walters(p.s, cl->tan_phi, cl->B) : stress::make_walters(p.s);
        },
        py::arg("scene"), py::arg("closure") = py::none(),
        "The Walters model of a scene (tan_phi by Jenike's rule, B by Eq. (eq-B), or from a closure).");

    // ---- discharge -----------------------------------------------------------------------
    py::class_<discharge_out>(m, "DischargeResult", "A discharge M(t), Q(t): see grandis.discharge.")
        .def_property_readonly("model", [](const discharge_out& o) { return model_name(o.r.used); })
        .def_property_readonly("solver", [](const discharge_out& o) { return dynamics::to_string(o.r.method); })
        .def_property_readonly("end", [](const discharge_out& o) { return dynamics::to_string(o.r.end); },
                               "'emptied', 'arrested' or 'unfinished' (t_max reached)")
        .def_property_readonly("outcome", [](const discharge_out& o) { return dynamics::to_string(o.r.end); })
        .def_property_readonly("discharge_time", [](const discharge_out& o) { return o.r.discharge_time; }, "s")
        .def_property_readonly("mass_left", [](const discharge_out& o) { return o.r.mass_left; }, "kg")
        .def_property_readonly("flow_rate_start", [](const discharge_out& o) { return o.r.flow_rate_start; }, "kg/s")
        .def_property_readonly("flow_rate_end", [](const discharge_out& o) { return o.r.flow_rate_end; }, "kg/s")
        .def_property_readonly("rhs_evaluations", [](const discharge_out& o) { return o.r.rhs_evaluations; })
        .def_property_readonly("steps", [](const discharge_out& o) { return o.r.steps; })
        .def_property_readonly("model_error_estimate", [](const discharge_out& o) { return o.r.model_error_estimate; })
        .def_property_readonly("t", [](const discharge_out& o) { return to_numpy(o.r.time); }, "times (s)")
        .def_property_readonly("M", [](const discharge_out& o) { return to_numpy(o.r.mass); }, "mass in the silo (kg)")
        .def_property_readonly("Q", [](const discharge_out& o) { return to_numpy(o.r.flow_rate); },
                               "flow rate -dM/dt (kg/s)")
        .def_property_readonly("dQdt", [](const discharge_out& o) { return to_numpy(o.r.flow_rate_rate); },
                               "dQ/dt (kg/s^2)")
        .def("__repr__", [](const discharge_out& o) {
            std::ostringstream os;
            os.precision(10);
            os << "grandis.DischargeResult(model='" << model_name(o.r.used) << "', end='"
               << dynamics::to_string(o.r.end) << "', discharge_time=" << o.r.discharge_time
               << ", mass_left=" << o.r.mass_left << ", points=" << o.r.time.size() << ")";
            return os.str();
        })
        // Pickled whole (a worker of a multiprocessing sweep sends its results back this way).
        .def(py::pickle(
            [](const discharge_out& o) {
                const auto& r = o.r;
                return py::make_tuple(static_cast<int>(r.used), static_cast<int>(r.method), static_cast<int>(r.end),
                                      r.discharge_time, r.mass_left, r.flow_rate_start, r.flow_rate_end, r.rhs_evaluations,
                                      r.steps, r.model_error_estimate, to_numpy(r.time), to_numpy(r.mass),
                                      to_numpy(r.flow_rate), to_numpy(r.flow_rate_rate), o.rtol);
            },
            [](const py::tuple& t) {
                if (t.size() != 15) throw py::value_error("DischargeResult: a pickled state of 15 values");
                auto in_range = [&](std::size_t i, int last) {
                    const int v = t[i].cast<int>();
                    if (v < 0 || v > last) throw py::value_error("DischargeResult: a pickled state out of range");
                    return v;
                };
                discharge_out o;
                auto& r = o.r;
                r.used = static_cast<dynamics::model>(in_range(0, static_cast<int>(dynamics::model::automatic)));
                r.method = static_cast<dynamics::solver>(in_range(1, static_cast<int>(dynamics::solver::automatic)));
                r.end = static_cast<dynamics::outcome>(in_range(2, static_cast<int>(dynamics::outcome::unfinished)));
                r.discharge_time = t[3].cast<double>();
                r.mass_left = t[4].cast<double>();
                r.flow_rate_start = t[5].cast<double>();
                r.flow_rate_end = t[6].cast<double>();
                r.rhs_evaluations = t[7].cast<long>();
                r.steps = t[8].cast<long>();
                r.model_error_estimate = t[9].cast<double>();
                r.time = t[10].cast<std::vector<double>>();
                r.mass = t[11].cast<std::vector<double>>();
                r.flow_rate = t[12].cast<std::vector<double>>();
                r.flow_rate_rate = t[13].cast<std::vector<double>>();
                o.rtol = t[14].cast<double>();
                return o;
            }));
    m.def("discharge", &run_discharge, py::arg("scene"), py::arg("initial_mass"), py::kw_only(),
          py::arg("model") = "automatic", py::arg("solver") = "auto", py::arg("rtol") = py::float_(1e-8),
          py::arg("t_max") = py::none(), py::arg("grid") = py::none(), py::arg("start") = "rest",
          py::arg("closure") = py::none(),
          "The whole discharge of a scene from initial_mass (kg).\n\n"
          "model: 'automatic' (the cheapest model whose estimated error is below rtol),\n"
          "  'quasi-static' (Eq. diff), 'orifice-plate', 'inertial'.\n"
          "solver: 'auto' (the quadrature for the quasi-static models; for the inertial model dopri5,\n"
          "  or cvode-bdf where it is stiff, each falling back on the other; DischargeResult.solver\n"
          "  names the one that ran), 'cvode-bdf', 'cvode-adams', 'quadrature' (quasi-static models),\n"
          "  'dopri5', 'rk4'.\n"
          "rtol: relative tolerance in [1e-14, 0.1]; t_max: time limit (s), None for none.\n"
          "grid: None (200 points over the discharge), a number of points over the discharge,\n"
          "  or ascending times (s). start: the inertial model's initial rate, 'rest' or 'quasi-static'.\n"
          "Returns a DischargeResult: end, discharge_time, mass_left and arrays t, M, Q.");

    m.def("discharge_balance", &run_balance_discharge, py::arg("scene"), py::arg("initial_mass"), py::kw_only(),
          py::arg("variant") = "paper", py::arg("parameter") = py::none(), py::arg("transition_height") = py::none(),
          py::arg("inertial") = false, py::arg("solver") = "auto", py::arg("rtol") = py::float_(1e-8),
          py::arg("t_max") = py::none(), py::arg("grid") = py::none(), py::arg("start") = "rest",
          py::arg("closure") = py::none(),
          "The discharge under a variant of the work-energy balance (docs/theory.md, \"The final stage:\n"
          "model variants\"), integrated in time: the balance is the model.\n\n"
          "variant: 'paper' (Eq. diff), 'plug-flow' (parameter: the speed ratio s in [0, 1], default 1),\n"
          "  'granular-temperature' (parameter: theta >= 0), 'flat-base' (parameter: the strength\n"
          "  lambda >= 0, default 1; transition_height (m), default the stagnant cone's height).\n"
          "inertial: False, the first-order balance (Q = sqrt(g H / c)); True, with the column's and the\n"
          "  piston's inertia (second order in M).\n"
          "solver: 'auto' (dopri5, then cvode-bdf), 'quadrature' (first order only), 'cvode-bdf',\n"
          "  'cvode-adams', 'dopri5', 'rk4'. rtol, t_max, grid, start and closure as discharge().\n"
          "Returns a DischargeResult.");

    // ---- DEM -----------------------------------------------------------------------------
    std::string dem_doc =
        "A DEM silo run (the paper's protocol: fill, settle, piston, unplug, discharge).\n"
        "Keywords (default: the reference scene D_s = 12 d, D_o = 4 d, 3000 glass grains):\n";
    {
        dem::silo_config d{};
        for (const auto& f : dem_fields()) {
            std::ostringstream os;
            os << "  " << f.name << " = " << f.ref(d) << ": " << f.doc << "\n";
            dem_doc += os.str();
        }
        dem_doc += "  grains = 3000, seed = 1, threads = 1, smooth_samples = 10, reinsert = False,\n"
                   "  limit_force = False, energy_balance = True (False: the contacts' energy columns are nan, the same\n"
                   "  trajectory, ~10 % faster), pour = True, progress = False, out_dir = '' (files kept there)\n";
    }
    auto dem_cls = py::class_<py_silo_config>(m, "SiloConfig", dem_doc.c_str());
    dem_cls
        .def(py::init([](const py::kwargs& kw) { return silo_config_from(kw); }))
        .def_property_readonly("grains", [](const py_silo_config& p) { return p.c.grains; })
        .def_property_readonly("seed", [](const py_silo_config& p) { return p.c.seed; })
        .def_property_readonly("threads", [](const py_silo_config& p) { return p.c.threads; })
        .def_property_readonly("smooth_samples", [](const py_silo_config& p) { return p.c.smooth_samples; })
        .def_property_readonly("reinsert", [](const py_silo_config& p) { return p.c.reinsert; })
        .def_property_readonly("limit_force", [](const py_silo_config& p) { return p.c.limit_force; })
        .def_property_readonly("pour", [](const py_silo_config& p) { return p.c.pour; })
        .def_property_readonly("progress", [](const py_silo_config& p) { return p.c.progress; })
        .def_property_readonly("energy_balance", [](const py_silo_config& p) { return p.c.energy_balance; })
        .def_property_readonly("out_dir", [](const py_silo_config& p) { return p.c.out_dir; })
        .def_property_readonly("contact_law", [](const py_silo_config& p) { return std::string(dem::contact_model_name(p.c.contact_law)); },
                               "'hertz' (LIGGGHTS' hertz/history) or 'hooke' (hooke/history)")
        .def("as_dict", [](const py_silo_config& p) { return silo_config_dict(p.c); },
             "Every keyword and its value: SiloConfig(**c.as_dict()) == c.")
        .def("__repr__", [](const py_silo_config& p) { return silo_config_repr(p.c); })
        .def("__eq__", [](const py_silo_config& a, const py::object& b) -> py::object {
            if (!py::isinstance<py_silo_config>(b)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
            return py::bool_(silo_config_dict(a.c).equal(silo_config_dict(b.cast<const py_silo_config&>().c)));
        })
        .def("__hash__", [](const py_silo_config& p) { return py::hash(py::tuple(silo_config_dict(p.c).attr("values")())); })
        .def(py::pickle([](const py_silo_config& p) { return silo_config_dict(p.c); },
                        [](const py::dict& state) { return silo_config_from(state); }))
        .def_property_readonly("scene", [](const py_silo_config& p) { return py_scene{p.c.physics}; })
        .def("run", &run_dem, "Runs the protocol to the end; returns a DemResult.");
    for (const auto& f : dem_fields()) {
        auto ref = f.ref;
        dem_cls.def_property_readonly(
            f.name, [ref](const py_silo_config& p) { auto c = p.c; return ref(c); }, f.doc);
    }
    m.def("run_dem", &run_dem, py::arg("config"), "Runs a SiloConfig; the same as config.run().");

    using R = dem::silo_result;
    py::class_<py_dem_result>(m, "DemResult",
                              "The summary of a DEM run (as `grandis dem --json`) and its time series as arrays.")
        .def("__repr__", [](const py_dem_result& r) {
            std::ostringstream os;
            os.precision(10);
            py::ssize_t rows = 0;
            for (auto item : r.series) {
                rows = py::len(item.second);
                break;
            }
            os << "grandis.DemResult(outcome='" << r.summary.outcome << "', grains=" << r.summary.grains
               << ", discharged_grains=" << r.summary.discharged_grains << ", discharge_time=" << r.summary.discharge_time
               << ", Q_mean=" << r.summary.Q_mean << ", rows=" << rows;
            if (!r.out_dir.empty()) os << ", out_dir=" << std::string(py::repr(py::str(r.out_dir)));
            os << ")";
            return os.str();
        })
        .def_property_readonly("config", [](const py_dem_result& r) { return py_silo_config{r.config}; },
                               "the SiloConfig that ran")
        .def_property_readonly("series", [](const py_dem_result& r) { return r.series; },
                               "dict: column of series.csv -> NumPy array (one row per sample)")
        .def_property_readonly("t", [](const py_dem_result& r) { return series_column(r, "t"); }, "times (s)")
        .def_property_readonly("M", [](const py_dem_result& r) { return series_column(r, "M"); },
                               "mass in the silo (kg)")
        .def_property_readonly("Q", [](const py_dem_result& r) { return series_column(r, "Q"); },
                               "flow rate over each sample interval (kg/s)")
        .def_property_readonly("out_dir", [](const py_dem_result& r) { return r.out_dir; })
        .def_property_readonly("outcome", [](const py_dem_result& r) { return r.summary.outcome; },
                               "'emptied', 'clogged', 't_max' or 'interrupted' (SIGINT during the run)")
        .def_property_readonly("stopped_at", [](const py_dem_result& r) { return r.summary.stopped_at; },
                               "simulated time of an interruption (s)")
        .def_property_readonly("checkpoint", [](const py_dem_result& r) { return r.summary.checkpoint; },
                               "the checkpoint an interrupted run wrote into out_dir ('' without out_dir)")
        // A column too short for a bulk value gives None, as the JSON summary's null.
        .def_property_readonly("bulk_density", [](const py_dem_result& r) -> std::optional<double> {
            if (!r.summary.bulk_density_measured) return std::nullopt;
            return r.summary.bulk_density;
        }, "bulk density of the settled column (kg/m^3); None where bulk_density_note says it cannot be measured")
        .def_property_readonly("packing_fraction", [](const py_dem_result& r) -> std::optional<double> {
            if (!r.summary.bulk_density_measured) return std::nullopt;
            return r.summary.packing_fraction;
        }, "packing fraction of the settled column; None where bulk_density cannot be measured")
#define GRANDIS_PY_FIELD(name) .def_property_readonly(#name, [](const py_dem_result& r) { return r.summary.name; })
            GRANDIS_PY_FIELD(grains) GRANDIS_PY_FIELD(dt) GRANDIS_PY_FIELD(threads) GRANDIS_PY_FIELD(settled)
                GRANDIS_PY_FIELD(settle_time) GRANDIS_PY_FIELD(t_unplug) GRANDIS_PY_FIELD(bulk_density_measured)
                GRANDIS_PY_FIELD(bulk_density_note)
                    GRANDIS_PY_FIELD(fill_height) GRANDIS_PY_FIELD(base_pressure_static)
                        GRANDIS_PY_FIELD(wall_force_static) GRANDIS_PY_FIELD(base_pressure_piston)
                            GRANDIS_PY_FIELD(Q_mean) GRANDIS_PY_FIELD(discharge_time) GRANDIS_PY_FIELD(discharged_mass)
                                GRANDIS_PY_FIELD(discharged_grains) GRANDIS_PY_FIELD(remaining_grains)
                                    GRANDIS_PY_FIELD(particle_steps_per_second) GRANDIS_PY_FIELD(memory_per_grain)
                                        GRANDIS_PY_FIELD(energy_balance);
#undef GRANDIS_PY_FIELD
    (void)sizeof(R);

    // ---- fits ----------------------------------------------------------------------------
    py::class_<flow::exponential_rate<double>>(m, "ExponentialRate",
                                               "Q(M) = (Q_end - Q_ini) exp(-M/M_decay) + Q_ini, the paper's fit form.")
        .def(py::init([](const py::object& initial_rate, const py::object& final_rate, const py::object& decay_mass) {
                 return flow::exponential_rate<double>{as_double("initial_rate", initial_rate), as_double("final_rate", final_rate),
                                                       as_double("decay_mass", decay_mass)};
             }),
             py::kw_only(), py::arg("initial_rate"), py::arg("final_rate"), py::arg("decay_mass"))
        .def_readonly("initial_rate", &flow::exponential_rate<double>::initial_rate, "Q_ini (kg/s)")
        .def_readonly("final_rate", &flow::exponential_rate<double>::final_rate, "Q_end (kg/s)")
        .def_readonly("decay_mass", &flow::exponential_rate<double>::decay_mass, "M_decay (kg)")
        .def("__call__", [](const flow::exponential_rate<double>& law, const double_array& mass) {
                 return elementwise(mass, [&law](double m) { return law(m); });
             },
             py::arg("mass"));
    m.def("scene_parameters", &scene_parameter_list,
          "The scene's parameters, one dict each (name, flag, key, key_with_unit, unit, lower, lower_closed, upper,\n"
          "upper_closed, range, theory, dem, physical, default, description): the table the program's flags, the\n"
          "JSON keys, the study files and these keywords are made from.");
    py::class_<analysis::fitted_parameter>(m, "FittedParameter", "An estimate with its standard error and 95 % interval.")
        .def_readonly("value", &analysis::fitted_parameter::value)
        .def_readonly("standard_error", &analysis::fitted_parameter::standard_error)
        .def_readonly("lower", &analysis::fitted_parameter::lower, "2.5 % end of the 95 % interval")
        .def_readonly("upper", &analysis::fitted_parameter::upper, "97.5 % end of the 95 % interval")
        .def("covers", &analysis::fitted_parameter::covers, py::arg("x"));
    py::class_<analysis::exponential_rate_fit>(m, "ExponentialRateFit",
                                               "Levenberg-Marquardt fit of Q(M) with intervals; estimates only when converged.")
        .def_property_readonly("outcome", [](const analysis::exponential_rate_fit& f) { return std::string(analysis::name(f.outcome)); },
                               "'converged', 'not_identifiable' or 'too_few_points'")
        .def_readonly("reason", &analysis::exponential_rate_fit::reason, "every identifiability rule that failed, with numbers")
        .def_readonly("samples", &analysis::exponential_rate_fit::samples)
        .def_readonly("degrees_of_freedom", &analysis::exponential_rate_fit::degrees_of_freedom)
        .def_property_readonly("initial_rate", [](const analysis::exponential_rate_fit& f) -> py::object {
            return f.estimates ? py::cast(f.estimates->initial_rate) : py::none(); }, "Q_ini (kg/s), None unless converged")
        .def_property_readonly("final_rate", [](const analysis::exponential_rate_fit& f) -> py::object {
            return f.estimates ? py::cast(f.estimates->final_rate) : py::none(); }, "Q_end (kg/s), None unless converged")
        .def_property_readonly("decay_mass", [](const analysis::exponential_rate_fit& f) -> py::object {
            return f.estimates ? py::cast(f.estimates->decay_mass) : py::none(); }, "M_decay (kg), None unless converged")
        .def_property_readonly("law", [](const analysis::exponential_rate_fit& f) -> py::object {
            return f.estimates ? py::cast(f.estimates->law()) : py::none(); }, "the fitted ExponentialRate Q(M), None unless converged")
        .def_readonly("residual_standard_deviation", &analysis::exponential_rate_fit::residual_standard_deviation,
                      "s = sqrt(RSS / (n - 3)) (kg/s; of the weighted residuals where rate_sd was given)")
        .def("__repr__", [](const analysis::exponential_rate_fit& f) {
            std::string t = "ExponentialRateFit(outcome='";
            t += analysis::name(f.outcome);
            t += "'";
            if (f.estimates) {
                t += ", initial_rate=";
                t += grandis::detail::fmt(f.estimates->initial_rate.value);
                t += ", final_rate=";
                t += grandis::detail::fmt(f.estimates->final_rate.value);
                t += ", decay_mass=";
                t += grandis::detail::fmt(f.estimates->decay_mass.value);
            }
            t += ", samples=";
            t += std::to_string(f.samples);
            t += ")";
            return t;
        });
    m.def(
        "fit_exponential_rate",
        [](py::array_t<double, py::array::c_style | py::array::forcecast> mass,
           py::array_t<double, py::array::c_style | py::array::forcecast> rate,
           std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>> rate_sd) {
            if (mass.ndim() != 1 || rate.ndim() != 1 || (rate_sd && rate_sd->ndim() != 1))
                raise_invalid("invalid parameter mass, rate, rate_sd: valid range is one-dimensional arrays", "mass",
                              py::int_(mass.ndim()), "one-dimensional arrays");
            const std::span<const double> sd = rate_sd ? std::span<const double>(rate_sd->data(), static_cast<std::size_t>(rate_sd->size()))
                                                       : std::span<const double>{};
            return analysis::fit_exponential_rate_lm(std::span<const double>(mass.data(), static_cast<std::size_t>(mass.size())),
                                                     std::span<const double>(rate.data(), static_cast<std::size_t>(rate.size())), sd);
        },
        py::arg("mass"), py::arg("rate"), py::arg("rate_sd") = py::none(),
        "Q(M) = (Q_end - Q_ini) exp(-M/M_decay) + Q_ini by Levenberg-Marquardt (analysis::fit_exponential_rate_lm),\n"
        "weighted by rate_sd (kg/s) where given, with standard errors and 95 % intervals (Student t) and an outcome:\n"
        "'not_identifiable' (with the reason) or 'too_few_points' where the data do not determine the parameters.");

    py::class_<analysis::discharge_log_fit>(m, "DischargeLogFit",
                                            "Q_ini, Q_end, M_decay of a discharge log (shot-noise weights) and the spread over windows.")
        .def_property_readonly("fit", [](const analysis::discharge_log_fit& f) { return f.nominal(); },
                               "the fit at the nominal (first) window: an ExponentialRateFit")
        .def_readonly("windows", &analysis::discharge_log_fit::windows, "the windows (s), the nominal one first")
        .def_readonly("converged", &analysis::discharge_log_fit::converged, "how many of the windows' fits converged")
        .def_readonly("initial_rate_half_range", &analysis::discharge_log_fit::initial_rate_half_range,
                      "half of max - min of Q_ini over the converged fits (kg/s)")
        .def_readonly("final_rate_half_range", &analysis::discharge_log_fit::final_rate_half_range,
                      "half of max - min of Q_end over the converged fits (kg/s)")
        .def_readonly("decay_mass_half_range", &analysis::discharge_log_fit::decay_mass_half_range,
                      "half of max - min of M_decay over the converged fits (kg)")
        .def_property_readonly(
            "rates", [](const analysis::discharge_log_fit& f) { return rates_dict(f.nominal_rates()); },
            "Q(M) at the nominal window: a dict of arrays time (s), mass (kg), flow_rate (kg/s), standard_error (kg/s)")
        .def_readonly("fits", &analysis::discharge_log_fit::fits,
                      "the fit at each window, in the order of windows (ExponentialRateFit; the first is fit)")
        .def_property_readonly(
            "window_rates",
            [](const analysis::discharge_log_fit& f) {
                py::list out;
                for (const auto& r : f.rates) out.append(rates_dict(r));
                return out;
            },
            "Q(M) at each window, in the order of windows: dicts as rates");
    m.def(
        "fit_discharge_log",
        [](const double_array& time, const double_array& discharged_mass, const double_array& mass_in_silo,
           const py::object& window_arg, const py::object& window_spread_arg, const py::object& mass_min_arg,
           const py::object& stride_arg) {
            const double window = as_double("window", window_arg), window_spread = as_double("window_spread", window_spread_arg);
            const double mass_min = as_double("mass_min", mass_min_arg), stride = as_double("stride", stride_arg);
            if (time.ndim() != 1 || discharged_mass.ndim() != 1 || mass_in_silo.ndim() != 1)
                raise_invalid("invalid parameter time, discharged_mass, mass_in_silo: valid range is one-dimensional arrays", "time",
                              py::int_(time.ndim()), "one-dimensional arrays");
            auto span = [](const double_array& a) { return std::span<const double>(a.data(), static_cast<std::size_t>(a.size())); };
            return analysis::fit_discharge_log(span(time), span(discharged_mass), span(mass_in_silo),
                                               analysis::spread_windows(span(time), window, window_spread), mass_min, stride);
        },
        py::arg("time"), py::arg("discharged_mass"), py::arg("mass_in_silo"), py::kw_only(), py::arg("window"),
        py::arg("window_spread") = py::float_(0.4), py::arg("mass_min") = py::float_(0.0), py::arg("stride") = py::float_(0.0),
        "A discharge log (t_i, discharged mass, mass in the silo) to Q_ini, Q_end, M_decay: Q(M) from least-squares\n"
        "slopes over windows, the exponential fit weighted for shot noise (sd of a window's Q ~ sqrt(Q)), and the\n"
        "spread of the estimates over the windows (1 -+ window_spread) x window (analysis::fit_discharge_log);\n"
        "stride 0: disjoint windows (overlapping ones correlate the rates, which the fit does not allow for).");

    // ---- the study -----------------------------------------------------------------------
    m.def("run_study", &run_study_file, py::arg("study_file"), py::arg("out_dir"), py::kw_only(), py::arg("jobs") = py::int_(1),
          py::arg("threads") = py::int_(1), py::arg("checkpoint_wall") = py::float_(180.0), py::arg("max_rows") = py::int_(5000),
          "Runs (or resumes) a study file into out_dir, as `grandis study` (docs/validation.md, \"Study\"): one settled column\n"
          "per (geometry, seed), shared by its piston masses; finished points are skipped, damaged ones run again. Ctrl-C\n"
          "(SIGINT) stops it with every running point saved ('interrupted': True); the same call goes on. Returns the\n"
          "summary: points, ran, skipped, rerun_damaged, failed, columns_built, left, interrupted, wall_time_s, failures\n"
          "[(id, why)], notes.");
    m.def("study_report", &run_study_report, py::arg("study_dir"), py::arg("out_dir") = py::none(), py::kw_only(),
          py::arg("twin") = py::none(), py::arg("reference") = "g12", py::arg("window") = py::float_(0.05),
          py::arg("skip") = py::float_(0.1), py::arg("plateau_fraction") = py::float_(0.25), py::arg("window_spread") = py::float_(0.4),
          py::arg("min_windows") = py::int_(12), py::arg("sweep_pressure") = py::float_(4e4), py::arg("high_pressure") = py::float_(1e4),
          py::arg("low_pressure") = py::float_(7e3),
          "The report of a study folder, as `grandis report` computes it (docs/validation.md, \"The study's results\"):\n"
          "a dict with Q_free, points (each with its Q_ini, Q_end, M_decay, intervals, theory and windowed rates as arrays),\n"
          "scenes (the seeds together), exponents (every power law fitted), fits (fits.json), clogged, left_out, and twin\n"
          "(the comparison with the twin study, or None). With out_dir, writes the same files as `grandis report`.");
    m.def("read_points", &read_study_points, py::arg("study_dir"),
          "The finished points of a study folder (points/ID.json and ID.csv), each checked by its seal and its CSV's hash:\n"
          "a list of dicts with id, json (the point's JSON), series (column -> array) and the two paths. A damaged point\n"
          "raises InvalidParameter naming the file.");

    m.attr("standard_gravity") = standard_gravity;
}
