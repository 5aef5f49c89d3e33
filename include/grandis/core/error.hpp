#pragma once
// Errors raised by grandis. Every message names the parameter, its value and the
// valid range, so that a user can fix the input without reading the source.

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace grandis {

/// A number as the shortest %g text that reads back to the same double (0.006, not
/// 0.0060000000000000001; 17 significant digits at most): what an error message shows.
[[nodiscard]] inline std::string shortest_text(double v) {
    char buf[40];
    for (int digits = 1; digits <= 17; ++digits) {
        std::snprintf(buf, sizeof buf, "%.*g", digits, v);
        if (std::strtod(buf, nullptr) == v) break;
    }
    return buf;
}

/// Thrown when an input parameter is outside its valid range (or NaN/infinite).
class invalid_parameter : public std::invalid_argument {
public:
    /// The parameter's name, its offending value and its valid range, as the message shows them.
    invalid_parameter(std::string_view parameter, double value, std::string_view valid_range)
        : std::invalid_argument(compose(parameter, value, valid_range)),
          parameter_(parameter), value_(value), valid_range_(valid_range) {}

    /// The name of the offending parameter (e.g. "orifice_diameter").
    [[nodiscard]] const std::string& parameter() const noexcept { return parameter_; }
    /// The offending value.
    [[nodiscard]] double value() const noexcept { return value_; }
    /// The valid range, in words (e.g. "(0, silo_diameter) m").
    [[nodiscard]] const std::string& valid_range() const noexcept { return valid_range_; }

private:
    static std::string compose(std::string_view p, double v, std::string_view range) {
        std::string m = "invalid parameter ";
        m += p;
        m += " = ";
        m += shortest_text(v);
        m += ": valid range is ";
        m += range;
        return m;
    }
    std::string parameter_;
    double value_;
    std::string valid_range_;
};

/// Thrown when a model is evaluated where it has no real solution and the caller asked
/// for a value rather than an outcome (e.g. the bracket of Eq. (diff) is negative).
class model_breakdown : public std::domain_error {
public:
    using std::domain_error::domain_error;
};

/// Thrown when a series that grandis sums term by term has not converged within its
/// budget of terms; the message names the function, its argument and the budget.
class series_not_converged : public std::runtime_error {
public:
    /// The function whose series did not converge, its argument and the budget of terms.
    series_not_converged(std::string_view function, double argument, unsigned long long max_terms)
        : std::runtime_error(compose(function, argument, max_terms)), function_(function) {}

    /// The name of the function.
    [[nodiscard]] const std::string& function() const noexcept { return function_; }

private:
    static std::string compose(std::string_view f, double x, unsigned long long n) {
        std::ostringstream os;
        os << f << "(" << shortest_text(x) << "): the series did not converge to working precision within " << n << " terms";
        return os.str();
    }
    std::string function_;
};

/// Thrown when a file cannot be written (a full disk, a file-size limit, a failing
/// device, a folder that refuses the file): the message names the file and the system's
/// reason. A program that writes results treats it apart from bad input (`grandis`
/// exits 3, bad input 2).
class io_error : public std::runtime_error {
public:
    /// `what` says what could not be done with `path` (the message is `what` as given).
    io_error(const std::string& what, std::string path) : std::runtime_error(what), path_(std::move(path)) {}

    /// The file that could not be written.
    [[nodiscard]] const std::string& path() const noexcept { return path_; }

private:
    std::string path_;
};

} // namespace grandis
