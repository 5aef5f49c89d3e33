#pragma once
// grain_array: the read-only view through which particle_system publishes its grain
// arrays (the system, edit() and the checkpoint's field lists write them).

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

namespace grandis::dem {

class particle_system;

/// A read-only view of one of particle_system's arrays: indexing, iteration, size(),
/// data() and comparison are const, so a caller cannot write a grain's state past the
/// system (which would leave the cells and neighbour list stale). The system writes the
/// storage itself; edit() hands a callback the mutable arrays (particle_system::arrays).
template <class T>
class grain_array {
public:
    grain_array() = default;
    /// Copies the values (a snapshot of the array, detached from the system).
    grain_array(const grain_array&) = default;
    /// Moves the values.
    grain_array(grain_array&&) noexcept = default;
    ~grain_array() = default;

    /// Element i, unchecked (i < size()).
    [[nodiscard]] const T& operator[](std::size_t i) const { return v_[i]; }
    /// Element i; std::out_of_range if i >= size().
    [[nodiscard]] const T& at(std::size_t i) const { return v_.at(i); }
    /// The contiguous storage, read-only.
    [[nodiscard]] const T* data() const noexcept { return v_.data(); }
    /// Number of elements (grains; 3 per grain for the wall histories).
    [[nodiscard]] std::size_t size() const noexcept { return v_.size(); }
    /// Whether the array has no element.
    [[nodiscard]] bool empty() const noexcept { return v_.empty(); }
    /// Const iterator to the first element.
    [[nodiscard]] auto begin() const noexcept { return v_.cbegin(); }
    /// Const iterator past the last element.
    [[nodiscard]] auto end() const noexcept { return v_.cend(); }
    /// The underlying vector, read-only.
    [[nodiscard]] const std::vector<T>& vec() const noexcept { return v_; }
    /// The underlying vector, read-only (for functions taking a const std::vector&).
    operator const std::vector<T>&() const noexcept { return v_; } // NOLINT: a read-only view
    /// A read-only span over the elements.
    operator std::span<const T>() const noexcept { return v_; }    // NOLINT
    friend bool operator==(const grain_array& a, const grain_array& b) { return a.v_ == b.v_; }

private:
    friend class particle_system;
    friend struct raw_access; // not defined by the library: a test that builds an impossible state defines it
    template <class Archive, class System>
    friend void system_fields(Archive& a, System& s);
    template <class Archive, class System>
    friend void wall_history_fields(Archive& a, System& s);
    explicit grain_array(std::vector<T> v) : v_(std::move(v)) {}
    grain_array& operator=(const grain_array&) = default;
    grain_array& operator=(grain_array&&) noexcept = default;
    std::vector<T> v_;
};

} // namespace grandis::dem
