#pragma once
// The reference solver of the quasi-static models: their ODE dM/dt = -Q(M) is separable,
//   t(M) = integral_M^{M0} dM' / Q(M'),
// so the discharge time is one integral and M(t) on a grid follows by inverting t(M).
// The integrand 1/(p sqrt(H)) has a 1/sqrt singularity where H vanishes (the end of a
// free discharge, H(0) = 0, or an arrest at H(M_a) = 0). The substitution
// M = M_end + u^2 turns it into 2u / (p sqrt(H(M_end + u^2))), which is finite (and
// smooth) at u = 0 in both cases, and tanh-sinh quadrature (Boost.Math) converges
// double-exponentially on it. Templated on the scalar: double for speed, long double or
// Boost.Multiprecision for the references of the other solvers.

#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <limits>
#include <vector>

#include <boost/math/quadrature/gauss.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/math/quadrature/tanh_sinh.hpp>
#include <boost/math/tools/precision.hpp>
#include <boost/math/tools/toms748_solve.hpp>

#include <grandis/core/parameters.hpp>
#include <grandis/core/validation.hpp>
#include <grandis/dynamics/models.hpp>

namespace grandis::dynamics {

/// The result of the tanh-sinh reference: the discharge time and how it ended.
template <class T = double>
struct quadrature_result {
    /// emptied, or arrested where H vanishes with grains left.
    outcome end{outcome::emptied};
    T discharge_time{0};   ///< time to empty or to arrest (s)
    T mass_left{0};        ///< M at the end (kg): 0 when emptied
    T error_estimate{0};   ///< tanh-sinh's estimate of the absolute error of the time (s)
    T flow_rate_start{0};  ///< Q(M0) (kg/s)
    T flow_rate_end{0};    ///< Q at the end (kg/s): p sqrt(H(0)) when emptied, 0 when arrested
    std::size_t evaluations{0}; ///< integrand (H) evaluations
};

/// Tanh-sinh reference for the quasi-static (orifice_plate = false) and orifice-plate
/// models of a scene (Head = head_function), or for any first-order balance (Head =
/// balance_head of it). Keep one object per thread: building the abscissas is the
/// expensive part.
template <class T = double, class Head = head_function<T>>
class quadrature_solver {
public:
    /// max_refinements: the most tanh-sinh levels (each halves the step).
    explicit quadrature_solver(std::size_t max_refinements = 10) : integrator_(max_refinements) {}

    /// The discharge time and outcome. tolerance: tanh-sinh's termination tolerance (the
    /// error achieved is usually far below it: each level doubles the correct digits).
    quadrature_result<T> solve(const scene<T>& s, const T& initial_mass, bool orifice_plate,
                               T tolerance = boost::math::tools::root_epsilon<T>()) {
        return solve(s, stress::make_walters(s), initial_mass, orifice_plate, tolerance);
    }
    /// With an explicit Walters model (a closure such as Hagen's).
    quadrature_result<T> solve(const scene<T>& s, const stress::walters_model<T>& walters, const T& initial_mass,
                               bool orifice_plate, T tolerance = boost::math::tools::root_epsilon<T>())
        requires std::same_as<Head, head_function<T>>
    {
        setup(checked_scene(s, initial_mass), walters, initial_mass, orifice_plate);
        return solve_prepared(tolerance);
    }
    /// The same for a scene and M0 the caller has validated (core/validation.hpp).
    quadrature_result<T> solve(prevalidated_t, const scene<T>& s, const stress::walters_model<T>& walters,
                               const T& initial_mass, bool orifice_plate,
                               T tolerance = boost::math::tools::root_epsilon<T>())
        requires std::same_as<Head, head_function<T>>
    {
        setup(s, walters, initial_mass, orifice_plate);
        return solve_prepared(tolerance);
    }
    /// Under any head (balance_head of a first-order balance), Q = prefactor sqrt(H)
    /// (prefactor in kg m^-1/2 s^-1, > 0: the balance's prefactor()).
    quadrature_result<T> solve(const Head& head, const T& prefactor, const T& initial_mass,
                               T tolerance = boost::math::tools::root_epsilon<T>())
        requires(!std::same_as<Head, head_function<T>>)
    {
        validate_mass("initial_mass", initial_mass);
        if (!(prefactor > T(0)) || !(prefactor < T(std::numeric_limits<double>::max())))
            throw invalid_parameter("prefactor", static_cast<double>(prefactor), "(0, inf) kg m^-1/2 s^-1: Q = p sqrt(H)");
        head_.emplace(head);
        prefactor_ = prefactor;
        locate_end(initial_mass);
        return solve_prepared(tolerance);
    }

private:
    /// solve()'s integration once head_, prefactor_ and the end are set.
    quadrature_result<T> solve_prepared(T tolerance) {
        const T initial_mass = initial_mass_;
        quadrature_result<T> r;
        r.flow_rate_start = rate(initial_mass);
        if (!(head_start_ > T(0))) {  // no real flow rate at M0: arrested at once
            r.end = outcome::arrested;
            r.mass_left = initial_mass;
            return r;
        }
        r.end = end_ == outcome::arrested ? outcome::arrested : outcome::emptied;
        r.mass_left = end_mass_;
        r.flow_rate_end = r.end == outcome::emptied ? rate(T(0)) : T(0);
        T err = 0;
        met_no_flow_ = false;
        r.discharge_time = whole(tolerance, &err);
        if (met_no_flow_ && end_ == outcome::emptied) {
            // The integrand met H <= 0 inside (0, M0) although H(0) >= 0: a dip of H below
            // zero stops the column on the way. Locate it and integrate to it instead.
            find_end();
            if (end_ == outcome::arrested) {
                prepare_end();
                met_no_flow_ = false;
                r.discharge_time = whole(tolerance, &err);
            }
            r.end = end_;
            r.mass_left = end_mass_;
            r.flow_rate_end = r.end == outcome::emptied ? rate(T(0)) : T(0);
            if constexpr (!std::same_as<Head, head_function<T>>) {
                // The scan of arrest_mass for any head missed the dip the integrand met (one
                // narrower than its samples): the time integrated through H <= 0 is not the answer.
                if (end_ == outcome::emptied)
                    throw solver_failure("quadrature: H <= 0 inside the column where the arrest search found no zero (a "
                                         "dip narrower than its samples); try an ODE solver (dopri5, cvode-bdf)");
            }
        }
        r.error_estimate = err;
        r.evaluations = evaluations_;
        return r;
    }

public:

    /// M(t) at the (ascending, >= 0) times, by Newton on t(M) with the integral marched
    /// from grid point to grid point. Call after solve() on the same scene.
    std::vector<T> mass_on_grid(const std::vector<T>& times, const T& discharge_time,
                                T tolerance = boost::math::tools::root_epsilon<T>()) {
        using std::abs;
        using std::sqrt;
        std::vector<T> masses;
        masses.reserve(times.size());
        T u_prev = u_max_;
        T t_prev = 0;  // t at u_prev
        for (const T& t : times) {
            if (!(head_start_ > T(0))) { masses.push_back(initial_mass_); continue; }
            if (t >= discharge_time) { masses.push_back(end_mass_); continue; }
            if (t <= T(0)) { masses.push_back(initial_mass_); continue; }
            // Newton on F(u) = t_prev + int_u^{u_prev} g - t, dF/du = -g(u); bracketed in [0, u_prev].
            T lo = 0, hi = u_prev;
            T u = u_prev - (t - t_prev) / integrand(u_prev);
            if (!(u > lo && u < hi)) u = (lo + hi) / 2;
            T tu = 0;
            for (int it = 0; it < 60; ++it) {
                tu = t_prev + segment(u, u_prev, tolerance, nullptr);
                const T f = tu - t;
                if (f > T(0)) lo = u; else hi = u;  // t(u) decreases with u
                const T step = f / integrand(u);
                T next = u + step;
                if (!(next > lo && next < hi)) next = (lo + hi) / 2;
                const bool done = abs(next - u) <= T(8) * std::numeric_limits<T>::epsilon() * u_max_;
                u = next;
                if (done) break;
            }
            tu = t_prev + segment(u, u_prev, tolerance, nullptr);
            t_prev = tu;
            u_prev = u;
            masses.push_back(end_mass_ + u * u);
        }
        return masses;
    }

    /// Integrand (H) evaluations since construction.
    [[nodiscard]] std::size_t evaluations() const { return evaluations_; }

private:
    void setup(const scene<T>& s, const stress::walters_model<T>& walters, const T& initial_mass, bool orifice_plate) {
        using std::sqrt;
        head_.emplace(s, walters);
        prefactor_ = outlet_density(s) * orifice_area(s) * sqrt(T(2) * s.gravity);  // Eq. (diff)
        if (orifice_plate) prefactor_ *= orifice_plate_factor(s);
        locate_end(initial_mass);
    }

    /// From head_: H(M0), and the end (0, or the arrest where H(0) < 0 says there is one).
    void locate_end(const T& initial_mass) {
        evaluations_ = 0;
        initial_mass_ = initial_mass;
        head_start_ = H(initial_mass);
        end_mass_ = 0;
        end_ = outcome::emptied;
        if (head_start_ > T(0) && !(H(T(0)) >= T(0))) find_end();  // H(0) < 0: an arrest for sure
        prepare_end();
    }

    void prepare_end() {
        using std::sqrt;
        u_max_ = sqrt(T(initial_mass_ - end_mass_));
        const auto h = (*head_)(end_mass_);
        // At an arrest H(M_a) = 0 by definition; the root finder's residual is noise.
        end_head_ = end_ == outcome::arrested ? T(0) : T(h.head);
        end_slope_ = h.slope;
        end_curvature_ = h.curvature;
        // Where H(M_end) = 0 the integrand is 2 / (p sqrt(H/u^2)); H/u^2 is taken from the
        // Taylor series H' + H'' u^2/2 below u^2 = taylor_ (kg), where the direct quotient
        // would lose digits (an arrest: H is a difference of O(1) terms) or underflow. The
        // series' first neglected term, H''' u^4/6, is set by the mass over which H bends,
        // the decay mass M_x of e^{-M/M_x}, or by the whole range where that is shorter: the
        // cut is cbrt(eps) of that scale, which balances truncation against cancellation.
        // (Taken as cbrt(eps) (M0 - M_end) instead, a column of 4e5 M_x arresting 1 M_x above
        // the bottom used the series over a whole decay mass: its time was 1.6e-4 off.)
        const T eps = std::numeric_limits<T>::epsilon();
        using std::cbrt;
        const T range = initial_mass_ - end_mass_, mx = head_->decay_mass();
        const T scale = mx > T(0) && mx < range ? mx : range;  // decay_mass() is +inf for B = 0
        taylor_ = (end_ == outcome::arrested ? T(cbrt(eps)) : T(eps * eps)) * scale;
    }

    void find_end() {
        end_mass_ = arrest_mass(*head_, initial_mass_);
        end_ = end_mass_ > T(0) ? outcome::arrested : outcome::emptied;
    }

    T H(const T& m) {
        ++evaluations_;
        return head_->head(m);
    }
    T rate(const T& m) {
        using std::sqrt;
        const T h = H(m);
        return h > T(0) ? T(prefactor_ * sqrt(h)) : T(0);
    }

    /// g(u) = dt/du = 2u / (p sqrt(H(M_end + u^2))).
    T integrand(const T& u) {
        using std::sqrt;
        const T u2 = u * u;
        if (end_head_ > T(0)) {
            const T h = H(end_mass_ + u2);
            if (!(h > T(0))) { met_no_flow_ = true; return T(0); }
            return T(T(2) * u / (prefactor_ * sqrt(h)));
        }
        T q;  // H / u^2
        if (u2 <= taylor_) {
            q = end_slope_ + end_curvature_ * u2 / T(2);
        } else {
            q = H(end_mass_ + u2) / u2;
        }
        if (!(q > T(0))) { met_no_flow_ = true; return T(0); }
        return T(T(2) / (prefactor_ * sqrt(q)));
    }

    /// t over the whole discharge, u in [0, u_max], in pieces split at the masses
    /// M_end + 4^j M_x (M_x the decay mass of H): a tall column's H bends only within a
    /// few M_x of the bottom, a feature at u ~ sqrt(M_x) << u_max that tanh-sinh's
    /// level-to-level termination test can step over when given the interval whole.
    T whole(const T& tolerance, T* err) {
        using std::sqrt;
        const T range = initial_mass_ - end_mass_;
        const T mx = head_->decay_mass();
        T total = 0, e_total = 0, lower = 0;
        using std::max;
        for (T m = max(mx, T(range * T(1e-12))); m < range / T(4); m *= T(4)) {
            const T upper = sqrt(m);
            T e = 0;
            total += segment(lower, upper, tolerance, &e);
            e_total += e;
            lower = upper;
        }
        T e = 0;
        total += segment(lower, u_max_, tolerance, &e);
        if (err) *err = e_total + e;
        return total;
    }

    T segment(const T& a, const T& b, const T& tolerance, T* err) {
        if (!(b > a)) return T(0);
        auto f = [this](const T& u) { return integrand(u); };
        // Short pieces (the marching of mass_on_grid) are smooth on their own scale: 30-point
        // Gauss-Legendre is exact to rounding there, and tanh-sinh's abscissas would round
        // onto the end points of a very short interval.
        if (b - a <= T(1e-2) * u_max_) {
            if (err) *err = T(0);
            return boost::math::quadrature::gauss<T, 30>::integrate(f, a, b);
        }
        // Pieces away from u = 0 (the marching): the integrand is smooth there, and adaptive
        // Gauss-Kronrod needs no abscissas next to a (tanh-sinh's round onto a > 0).
        if (a > T(0)) {
            T e = 0;
            const T v = boost::math::quadrature::gauss_kronrod<T, 31>::integrate(f, a, b, 15, tolerance, &e);
            if (err) *err = e;
            return v;
        }
        return integrator_.integrate(f, a, b, tolerance, err);
    }

    boost::math::quadrature::tanh_sinh<T> integrator_;
    std::optional<Head> head_;
    std::size_t evaluations_{0};
    T initial_mass_{0}, prefactor_{0}, head_start_{0}, end_mass_{0}, u_max_{0};
    T end_head_{0}, end_slope_{0}, end_curvature_{0}, taylor_{0};
    outcome end_{outcome::emptied};
    bool met_no_flow_{false};
};

} // namespace grandis::dynamics
