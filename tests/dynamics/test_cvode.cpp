// The CVODE wrapper on problems with closed-form solutions, and its error handling.
#include <doctest/doctest.h>

#include "relative.hpp"

#include <cmath>
#include <stdexcept>

#include <grandis/dynamics/cvode.hpp>

namespace cv = grandis::dynamics::cvode;

namespace {

// y' = -k y, y(0) = 1: y = e^{-k t}. Root: y - 1/2 (at t = ln 2 / k).
struct decay {
    double k{2.0};
    long calls{0};
    bool throw_at_call{false};
    long throw_after{-1};
};
int decay_rhs(void* d, double, const double* y, double* dy) {
    auto& p = *static_cast<decay*>(d);
    ++p.calls;
    if (p.throw_after >= 0 && p.calls > p.throw_after) throw std::logic_error("thrown by the right-hand side");
    dy[0] = -p.k * y[0];
    return cv::success;
}
int decay_jac(void* d, double, const double*, double* J) {
    J[0] = -static_cast<decay*>(d)->k;
    return cv::success;
}
int decay_root(void*, double, const double* y, double* g) {
    g[0] = y[0] - 0.5;
    return cv::success;
}
int always_recoverable(void*, double, const double*, double*) { return cv::recoverable; }

} // namespace

TEST_CASE("cvode: exponential decay to the closed form, both methods, with re-use") {
    for (auto m : {cv::method::bdf, cv::method::adams}) {
        cv::integrator integ(1, m);
        decay p;
        integ.bind({&p, &decay_rhs, &decay_jac, nullptr});
        for (double rtol : {1e-6, 1e-10}) {
            const double y0 = 1.0, atol = rtol * 1e-3;
            integ.reinit(0.0, &y0);
            integ.set_tolerances(rtol, &atol);
            double y = 0;
            CHECK(integ.advance(1.0, &y) == cv::integrator::stop::reached);
            CHECK(integ.time() == rel(1.0));
            CHECK(std::abs(y - std::exp(-2.0)) < 200 * rtol * std::exp(-2.0));
            const auto st = integ.stats();
            CHECK(st.steps > 0);
            CHECK(st.rhs_evaluations >= st.steps);
        }
        // CVodeReInit resets the counters and reproduces the same run exactly.
        const double y0 = 1.0, atol = 1e-9;
        integ.reinit(0.0, &y0);
        integ.set_tolerances(1e-6, &atol);
        double ya = 0, yb = 0;
        integ.advance(1.0, &ya);
        const long evals_a = integ.stats().rhs_evaluations;
        integ.reinit(0.0, &y0);
        integ.advance(1.0, &yb);
        CHECK(ya == yb);
        CHECK(integ.stats().rhs_evaluations == evals_a);
    }
}

TEST_CASE("cvode: root finding locates y = 1/2 at ln 2 / k") {
    cv::integrator integ(1, cv::method::bdf, 1);
    decay p;
    integ.bind({&p, &decay_rhs, &decay_jac, &decay_root});
    const double y0 = 1.0, atol = 1e-14;
    integ.reinit(0.0, &y0);
    integ.set_tolerances(1e-10, &atol);
    double y = 0;
    REQUIRE(integ.advance(10.0, &y) == cv::integrator::stop::root);
    CHECK(integ.time() == rel(std::log(2.0) / 2).epsilon(1e-8));
    CHECK(integ.roots_found()[0] != 0);
    CHECK(y == rel(0.5).epsilon(1e-8));
}

TEST_CASE("cvode: an exception in the right-hand side is rethrown, not lost in C") {
    cv::integrator integ(1, cv::method::bdf);
    decay p;
    p.throw_after = 5;
    integ.bind({&p, &decay_rhs, &decay_jac, nullptr});
    const double y0 = 1.0, atol = 1e-10;
    integ.reinit(0.0, &y0);
    integ.set_tolerances(1e-8, &atol);
    double y = 0;
    CHECK_THROWS_WITH_AS(integ.advance(1.0, &y), "thrown by the right-hand side", std::logic_error);
    // The integrator is still usable afterwards.
    p.throw_after = -1;
    integ.reinit(0.0, &y0);
    CHECK(integ.advance(1.0, &y) == cv::integrator::stop::reached);
}

TEST_CASE("cvode: failures become cvode::error naming CVODE's flag, with the captured message") {
    cv::integrator integ(1, cv::method::bdf);
    decay p;
    integ.bind({&p, &decay_rhs, &decay_jac, nullptr});
    const double y0 = 1.0, atol = 1e-14;
    integ.reinit(0.0, &y0);
    integ.set_tolerances(1e-12, &atol);
    integ.set_max_steps(3);
    double y = 0;
    try {
        integ.advance(100.0, &y);
        FAIL("expected CV_TOO_MUCH_WORK");
    } catch (const cv::error& e) {
        CHECK(e.flag() == CV_TOO_MUCH_WORK);
        CHECK(e.flag_name() == "CV_TOO_MUCH_WORK");
        CHECK(e.function() == "CVode");
        CHECK(std::string(e.what()).find("CV_TOO_MUCH_WORK") != std::string::npos);
        CHECK(!integ.last_message().empty());  // captured by the handler, not printed
    }
    // A right-hand side that is never defined: repeated recoverable failures.
    integ.bind({&p, &always_recoverable, nullptr, nullptr});
    integ.set_max_steps(500);
    integ.reinit(0.0, &y0);
    try {
        integ.advance(1.0, &y);
        FAIL("expected a failure");
    } catch (const cv::error& e) {
        CHECK(e.flag() < 0);
        CHECK(e.flag_name().rfind("CV_", 0) == 0);
    }
    CHECK(cv::flag_name(CV_TOO_MUCH_WORK) == "CV_TOO_MUCH_WORK");
    CHECK_THROWS_AS(cv::integrator(0, cv::method::bdf), std::invalid_argument);
}
