#pragma once
// A small RAII wrapper over CVODE (SUNDIALS 6.4).
//
// One integrator owns, in this order, a SUNContext, the state and tolerance N_Vectors,
// a dense SUNMatrix, a dense SUNLinearSolver and the CVODE memory; they are released in
// the reverse order. Every CVODE call is checked: a negative flag becomes a
// cvode::error naming the function and CVODE's flag (e.g. CV_TOO_MUCH_WORK) with the
// message CVODE would have printed, which is captured by an error handler instead.
// Exceptions thrown by a right-hand side, Jacobian or root function never cross the C
// boundary: they are stored, CVODE is told the call failed, and the stored exception is
// rethrown from the C++ call that started it. A right-hand side may also report a
// recoverable failure (a trial point outside the model's domain), on which CVODE retries
// with a smaller step. The integrator is built once and re-initialised with CVodeReInit
// for each solve, so a sweep does not reallocate.

#include <cstdlib>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

/// \namespace grandis::dynamics::cvode
/// An RAII wrapper over SUNDIALS CVODE (see the file comment).
namespace grandis::dynamics::cvode {

/// Linear multistep family: Adams-Moulton (non-stiff) or BDF (stiff).
enum class method { adams, bdf };

/// A CVODE call failed. flag_name() is CVODE's name for the flag, function() the call.
class error : public std::runtime_error {
public:
    /// `function`: the CVODE call; `flag`: its negative return flag; `flag_name`: CVODE's
    /// name of it; `message`: what CVODE's error handler received (may be empty).
    error(std::string function, int flag, std::string flag_name, const std::string& message)
        : std::runtime_error(function + " failed with " + flag_name +
                             (message.empty() ? std::string() : ": " + message)),
          function_(std::move(function)), flag_(flag), flag_name_(std::move(flag_name)) {}
    /// The CVODE function that failed (e.g. "CVode")
    [[nodiscard]] const std::string& function() const noexcept { return function_; }
    /// CVODE's return flag (< 0)
    [[nodiscard]] int flag() const noexcept { return flag_; }
    /// CVODE's name of the flag (e.g. "CV_TOO_MUCH_WORK")
    [[nodiscard]] const std::string& flag_name() const noexcept { return flag_name_; }

private:
    std::string function_;
    int flag_;
    std::string flag_name_;
};

/// CVODE's name of a return flag ("CV_TOO_MUCH_WORK"). CVodeGetReturnFlagName mallocs it.
inline std::string flag_name(int flag) {
    std::unique_ptr<char, decltype(&std::free)> name(CVodeGetReturnFlagName(flag), &std::free);
    return name ? std::string(name.get()) : std::string("flag ") + std::to_string(flag);
}

/// What the callbacks return: 0 success, > 0 recoverable (retry with a smaller step).
inline constexpr int success = 0;
/// A callback's recoverable failure: CVODE retries with a smaller step.
inline constexpr int recoverable = 1;

/// The problem an integrator solves, as plain function pointers on an opaque object so
/// that the hot path has no virtual call and no allocation. J is column-major n x n.
struct problem {
    /// The object handed to every callback (not owned)
    void* data{nullptr};
    /// Required: writes dy/dt at (t, y) into dydt (n values)
    int (*rhs)(void* data, double t, const double* y, double* dydt){nullptr};
    /// Optional: writes dF_i/dy_j into J[i + n j]; nullptr: CVODE's difference quotients
    int (*jacobian)(void* data, double t, const double* y, double* J){nullptr};
    /// Required when n_roots > 0: writes the n_roots root functions at (t, y) into g
    int (*roots)(void* data, double t, const double* y, double* g){nullptr};
};

/// Counters of the last solve (since the last reinit).
struct statistics {
    /// right-hand-side calls (CVodeGetNumRhsEvals; excludes those of difference-quotient Jacobians)
    long rhs_evaluations{0};
    /// internal steps taken
    long steps{0};
    /// Jacobian evaluations (analytic or by difference quotients)
    long jacobian_evaluations{0};
    /// root-function calls
    long root_evaluations{0};
    /// steps rejected by the local error test
    long error_test_failures{0};
};

/// A CVODE solver of n ODEs with dense linear algebra, owning every SUNDIALS object
/// (see the file comment); built once, bound to a problem, re-initialised per solve.
/// Not copyable or movable (CVODE holds its address).
class integrator {
public:
    /// n equations, n_roots root functions (0 for none).
    integrator(int n, method m, int n_roots = 0) : n_(n), n_roots_(n_roots) {
        if (n < 1) throw std::invalid_argument("cvode::integrator: n must be >= 1");
        SUNContext raw_ctx = nullptr;
        check(SUNContext_Create(nullptr, &raw_ctx), "SUNContext_Create");
        ctx_.reset(raw_ctx);
        y_.reset(N_VNew_Serial(n, ctx_.get()));
        atol_.reset(N_VNew_Serial(n, ctx_.get()));
        if (!y_ || !atol_) throw std::bad_alloc();
        N_VConst(0.0, y_.get());
        N_VConst(1e-12, atol_.get());
        matrix_.reset(SUNDenseMatrix(n, n, ctx_.get()));
        if (!matrix_) throw std::bad_alloc();
        solver_.reset(SUNLinSol_Dense(y_.get(), matrix_.get(), ctx_.get()));
        if (!solver_) throw std::bad_alloc();
        mem_.reset(CVodeCreate(m == method::bdf ? CV_BDF : CV_ADAMS, ctx_.get()));
        if (!mem_) throw std::bad_alloc();
        void* mem = mem_.get();
        check(CVodeSetErrHandlerFn(mem, &integrator::error_handler, this), "CVodeSetErrHandlerFn");
        check(CVodeInit(mem, &integrator::rhs_thunk, 0.0, y_.get()), "CVodeInit");
        check(CVodeSetUserData(mem, this), "CVodeSetUserData");
        check(CVodeSVtolerances(mem, 1e-6, atol_.get()), "CVodeSVtolerances");
        check(CVodeSetLinearSolver(mem, solver_.get(), matrix_.get()), "CVodeSetLinearSolver");
        check(CVodeSetMaxNumSteps(mem, 500000), "CVodeSetMaxNumSteps");
        check(CVodeSetMaxHnilWarns(mem, -1), "CVodeSetMaxHnilWarns");
        if (n_roots > 0) {
            check(CVodeRootInit(mem, n_roots, &integrator::roots_thunk), "CVodeRootInit");
            check(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn");
        }
    }

    integrator(const integrator&) = delete;
    integrator& operator=(const integrator&) = delete;
    integrator(integrator&&) = delete;  // CVODE holds `this` as its user data
    integrator& operator=(integrator&&) = delete;
    ~integrator() = default;

    /// Binds the problem (its Jacobian, if any, replaces CVODE's difference quotients).
    void bind(const problem& p) {
        if (!p.rhs) throw std::invalid_argument("cvode::integrator::bind: no right-hand side");
        if (n_roots_ > 0 && !p.roots) throw std::invalid_argument("cvode::integrator::bind: no root function");
        const bool had_jacobian = problem_.jacobian != nullptr;
        problem_ = p;
        if (p.jacobian || had_jacobian)
            check(CVodeSetJacFn(mem_.get(), p.jacobian ? &integrator::jacobian_thunk : nullptr), "CVodeSetJacFn");
    }

    /// Restarts at (t0, y0) with CVodeReInit: no reallocation, counters reset.
    void reinit(double t0, const double* y0) {
        for (int i = 0; i < n_; ++i) N_VGetArrayPointer(y_.get())[i] = y0[i];
        check(CVodeReInit(mem_.get(), t0, y_.get()), "CVodeReInit");
        t_ = t0;
    }

    /// Relative tolerance and one absolute tolerance per component.
    void set_tolerances(double rtol, const double* atol) {
        for (int i = 0; i < n_; ++i) N_VGetArrayPointer(atol_.get())[i] = atol[i];
        check(CVodeSVtolerances(mem_.get(), rtol, atol_.get()), "CVodeSVtolerances");
    }
    /// The integration does not step past t_stop (advance() then returns stop::stop_time).
    void set_stop_time(double t_stop) { check(CVodeSetStopTime(mem_.get(), t_stop), "CVodeSetStopTime"); }
    /// Largest step (0: none).
    void set_max_step(double h) { check(CVodeSetMaxStep(mem_.get(), h), "CVodeSetMaxStep"); }
    /// Most internal steps per advance() call (500000 unless set); more: a cvode::error CV_TOO_MUCH_WORK.
    void set_max_steps(long n) { check(CVodeSetMaxNumSteps(mem_.get(), n), "CVodeSetMaxNumSteps"); }
    /// +1: only increasing zero crossings, -1: only decreasing, 0: both; one per root.
    void set_root_directions(std::vector<int> directions) {
        check(CVodeSetRootDirection(mem_.get(), directions.data()), "CVodeSetRootDirection");
    }

    /// Why advance() returned.
    enum class stop { reached, root, stop_time };
    /// \var stop::reached
    /// t_out was reached
    /// \var stop::root
    /// a root function vanished (roots_found() says which)
    /// \var stop::stop_time
    /// the stop time of set_stop_time() was reached

    /// Integrates towards t_out (CV_NORMAL); the state at the returned time goes in y.
    stop advance(double t_out, double* y) {
        double t_ret = t_;
        pending_ = nullptr;
        const int flag = CVode(mem_.get(), t_out, y_.get(), &t_ret, CV_NORMAL);
        check(flag, "CVode");
        t_ = t_ret;
        for (int i = 0; i < n_; ++i) y[i] = N_VGetArrayPointer(y_.get())[i];
        if (flag == CV_ROOT_RETURN) return stop::root;
        if (flag == CV_TSTOP_RETURN) return stop::stop_time;
        return stop::reached;
    }

    /// Which root functions vanished at the last stop::root (size n_roots).
    [[nodiscard]] std::vector<int> roots_found() {
        std::vector<int> found(static_cast<std::size_t>(n_roots_), 0);
        if (n_roots_ > 0) check(CVodeGetRootInfo(mem_.get(), found.data()), "CVodeGetRootInfo");
        return found;
    }

    /// Interpolated state at t within the last step (CVodeGetDky, k = 0).
    void state_at(double t, double* y) {
        N_Vector tmp = N_VClone(y_.get());
        std::unique_ptr<_generic_N_Vector, decltype(&N_VDestroy)> guard(tmp, &N_VDestroy);
        check(CVodeGetDky(mem_.get(), t, 0, tmp), "CVodeGetDky");
        for (int i = 0; i < n_; ++i) y[i] = N_VGetArrayPointer(tmp)[i];
    }

    /// The time the last advance() returned at (or the reinit() time)
    [[nodiscard]] double time() const { return t_; }
    /// Number of equations n
    [[nodiscard]] int size() const { return n_; }

    /// The counters since the last reinit() (CVODE's getters).
    [[nodiscard]] statistics stats() const {
        statistics s;
        void* mem = mem_.get();
        long v = 0;
        check(CVodeGetNumRhsEvals(mem, &v), "CVodeGetNumRhsEvals");
        s.rhs_evaluations = v;
        check(CVodeGetNumSteps(mem, &v), "CVodeGetNumSteps");
        s.steps = v;
        check(CVodeGetNumJacEvals(mem, &v), "CVodeGetNumJacEvals");
        s.jacobian_evaluations = v;
        check(CVodeGetNumGEvals(mem, &v), "CVodeGetNumGEvals");
        s.root_evaluations = v;
        check(CVodeGetNumErrTestFails(mem, &v), "CVodeGetNumErrTestFails");
        s.error_test_failures = v;
        return s;
    }

    /// The last message CVODE sent to its error handler (warnings included).
    [[nodiscard]] const std::string& last_message() const noexcept { return message_; }

private:
    struct context_deleter { void operator()(SUNContext c) const noexcept { SUNContext_Free(&c); } };
    struct vector_deleter { void operator()(N_Vector v) const noexcept { N_VDestroy(v); } };
    struct matrix_deleter { void operator()(SUNMatrix m) const noexcept { SUNMatDestroy(m); } };
    struct solver_deleter { void operator()(SUNLinearSolver s) const noexcept { SUNLinSolFree(s); } };
    struct memory_deleter { void operator()(void* m) const noexcept { CVodeFree(&m); } };

    void check(int flag, const char* function) const {
        if (flag >= 0) return;
        if (pending_) {
            std::exception_ptr e = pending_;
            pending_ = nullptr;
            std::rethrow_exception(e);
        }
        throw error(function, flag, flag_name(flag), message_);
    }

    static int rhs_thunk(sunrealtype t, N_Vector y, N_Vector dydt, void* self_) {
        auto* self = static_cast<integrator*>(self_);
        try {
            return self->problem_.rhs(self->problem_.data, t, N_VGetArrayPointer(y), N_VGetArrayPointer(dydt));
        } catch (...) {
            self->pending_ = std::current_exception();
            return -1;
        }
    }
    static int jacobian_thunk(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* self_, N_Vector, N_Vector,
                              N_Vector) {
        auto* self = static_cast<integrator*>(self_);
        try {
            return self->problem_.jacobian(self->problem_.data, t, N_VGetArrayPointer(y), SUNDenseMatrix_Data(J));
        } catch (...) {
            self->pending_ = std::current_exception();
            return -1;
        }
    }
    static int roots_thunk(sunrealtype t, N_Vector y, sunrealtype* g, void* self_) {
        auto* self = static_cast<integrator*>(self_);
        try {
            return self->problem_.roots(self->problem_.data, t, N_VGetArrayPointer(y), g);
        } catch (...) {
            self->pending_ = std::current_exception();
            return -1;
        }
    }
    static void error_handler(int code, const char* module, const char* function, char* msg, void* self_) {
        auto* self = static_cast<integrator*>(self_);
        try {
            self->message_ = std::string(module ? module : "") + "::" + (function ? function : "") + " (" +
                             std::to_string(code) + "): " + (msg ? msg : "");
        } catch (...) {
            // Nothing may leave a C callback; an unrecorded message is the lesser harm.
        }
    }

    int n_;
    int n_roots_;
    double t_{0};
    problem problem_{};
    mutable std::exception_ptr pending_{};
    std::string message_{};
    // Declaration order is construction order; destruction runs the other way:
    // CVODE memory, linear solver, matrix, vectors, context.
    std::unique_ptr<_SUNContext, context_deleter> ctx_;
    std::unique_ptr<_generic_N_Vector, vector_deleter> y_;
    std::unique_ptr<_generic_N_Vector, vector_deleter> atol_;
    std::unique_ptr<_generic_SUNMatrix, matrix_deleter> matrix_;
    std::unique_ptr<_generic_SUNLinearSolver, solver_deleter> solver_;
    std::unique_ptr<void, memory_deleter> mem_;
};

} // namespace grandis::dynamics::cvode
