#pragma once
// Files written so that a failure is never silent: every stream is checked when it is
// closed (io_error naming the file and the system's reason), and a file that must be
// whole or absent is written under a temporary name and renamed once complete:
// atomic_output streams such a file; write_durably writes bytes held in memory and
// also flushes them to the disk (fsync) before and after the rename, for the files a
// long run resumes from (checkpoints, a study's finished points).

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>

#include <fcntl.h>
#include <unistd.h>

#include <grandis/core/error.hpp>

namespace grandis {

/// The system's reason for the failure `err` (an errno value), or "write failed" when
/// none was given (0).
[[nodiscard]] inline std::string io_reason(int err) {
    return err != 0 ? std::string(std::strerror(err)) : std::string("write failed");
}

/// Throws io_error ("cannot write PATH: reason") if a write to `f` failed.
inline void check_output(const std::ostream& f, const std::string& path) {
    if (!f) {
        const int err = errno;
        throw io_error("cannot write " + path + ": " + io_reason(err), path);
    }
}

/// Closes `f`, writing out what it still buffers, and throws io_error naming `path` if
/// that or any earlier write to it failed.
inline void close_output(std::ofstream& f, const std::string& path) {
    errno = 0;
    if (f.is_open()) f.close();
    check_output(f, path);
}

/// A file written as PATH.tmp and renamed over PATH by commit(), once every write and
/// the close succeeded: PATH holds either the complete new file or what it held before.
/// Destroyed without commit() (a failure, an exception on the way), it removes PATH.tmp.
/// A failed open, write, close or rename is an io_error naming the file; PATH.tmp is
/// removed first.
class atomic_output : public std::ofstream {
public:
    /// Opens PATH.tmp for writing (truncated); io_error if it cannot be created.
    explicit atomic_output(std::string path, std::ios::openmode mode = std::ios::out)
        : path_(std::move(path)), tmp_(path_ + ".tmp") {
        errno = 0;
        open(tmp_, mode | std::ios::out | std::ios::trunc);
        if (!is_open()) {
            const int err = errno;
            std::remove(tmp_.c_str());
            committed_ = true;
            throw io_error("cannot write " + path_ + ": " + io_reason(err), path_);
        }
    }
    /// Takes over the other's temporary file (the other then removes nothing).
    atomic_output(atomic_output&& o) noexcept
        : std::ofstream(std::move(o)), path_(std::move(o.path_)), tmp_(std::move(o.tmp_)), committed_(o.committed_) {
        o.committed_ = true;
    }
    atomic_output(const atomic_output&) = delete;
    atomic_output& operator=(const atomic_output&) = delete;
    atomic_output& operator=(atomic_output&&) = delete;
    /// Removes PATH.tmp unless commit() succeeded.
    ~atomic_output() override { discard(); }

    /// Closes PATH.tmp, checks every write and renames it over PATH. On any failure
    /// PATH.tmp is removed, PATH is left as it was, and io_error names PATH.
    void commit() {
        errno = 0;
        close();
        if (fail()) {
            const int err = errno;
            discard();
            throw io_error("cannot write " + path_ + ": " + io_reason(err), path_);
        }
        if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
            const int err = errno;
            discard();
            throw io_error("cannot write " + path_ + " (renaming " + tmp_ + "): " + io_reason(err), path_);
        }
        committed_ = true;
    }

    /// Closes and removes PATH.tmp (no-op once committed or discarded).
    void discard() noexcept {
        if (committed_) return;
        committed_ = true;
        if (is_open()) close();
        std::remove(tmp_.c_str());
    }

    /// The file this writes (PATH).
    [[nodiscard]] const std::string& path() const noexcept { return path_; }
    /// The temporary name written until commit() (PATH.tmp).
    [[nodiscard]] const std::string& temporary() const noexcept { return tmp_; }

private:
    std::string path_, tmp_;
    bool committed_{false};
};

/// Writes the concatenation of `parts` to `path` atomically and durably: PATH.tmp is
/// written, flushed to the disk (fsync), closed and renamed over PATH, then the folder's
/// entry is flushed. PATH holds either the complete new bytes or what it held before,
/// also after a power loss. A failed open, write, fsync, close or rename removes PATH.tmp
/// and is an io_error "cannot write <what>PATH: reason" (`what`: e.g. "checkpoint ").
inline void write_durably(const std::string& path, std::initializer_list<std::string_view> parts,
                          std::string_view what = {}) {
    const std::string tmp = path + ".tmp";
    const std::string name = std::string(what) + path;
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw io_error("cannot write " + std::string(what) + tmp + ": " + io_reason(errno), path);
    auto write_all = [fd](std::string_view bytes) {
        const char* c = bytes.data();
        std::size_t n = bytes.size();
        while (n > 0) {
            const ssize_t w = ::write(fd, c, n);
            if (w < 0 && errno == EINTR) continue;
            if (w <= 0) return false;
            c += w;
            n -= static_cast<std::size_t>(w);
        }
        return true;
    };
    errno = 0;
    bool written = true;
    for (std::string_view part : parts) written = written && write_all(part);
    written = written && ::fsync(fd) == 0;
    int err = errno;
    const bool closed = ::close(fd) == 0; // a deferred write error shows here
    if (written && !closed) err = errno;
    bool ok = written && closed;
    if (ok && std::rename(tmp.c_str(), path.c_str()) != 0) {
        ok = false;
        err = errno;
    }
    if (!ok) {
        std::remove(tmp.c_str());
        throw io_error("cannot write " + name + ": " + io_reason(err), path);
    }
    // The rename itself reaches the disk with the folder's entry.
    const auto slash = path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? std::string(".") : path.substr(0, slash + 1);
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
    }
}

} // namespace grandis
