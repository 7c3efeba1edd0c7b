// Helpers for tests that run the command-line tools as child processes (no
// shell): spawn with stdout/stderr to files, wait, send signals; and a tiny
// tmpfs for disk-full tests.
#pragma once

#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <spawn.h>
#include <sstream>
#include <string>
#include <sys/mount.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace wrinkle::test {

inline std::string readText(const std::filesystem::path& p) {
    std::ifstream is(p, std::ios::binary);
    std::stringstream s;
    s << is.rdbuf();
    return s.str();
}

struct ChildResult {
    int code = -1;    ///< exit status, -1 when killed by a signal
    int signal = 0;   ///< terminating signal, 0 when it exited
    std::string out, err;
};

/// A running tool: argv[0] is the executable path; stdout/stderr go to files in `dir`.
class Child {
public:
    Child(const std::vector<std::string>& argv, const std::filesystem::path& dir, const std::string& tag = "child",
          const std::string& stdinFile = "/dev/null")
        : out_(dir / (tag + ".stdout")), err_(dir / (tag + ".stderr")) {
        posix_spawn_file_actions_t fa;
        posix_spawn_file_actions_init(&fa);
        posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, stdinFile.c_str(), O_RDONLY, 0);
        posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        std::vector<char*> args;
        for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
        args.push_back(nullptr);
        const int rc = posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ);
        posix_spawn_file_actions_destroy(&fa);
        if (rc != 0) pid_ = -1;
    }
    Child(const Child&) = delete;
    Child& operator=(const Child&) = delete;
    ~Child() {
        if (pid_ > 0 && !done_) {
            ::kill(pid_, SIGKILL);
            int s = 0;
            ::waitpid(pid_, &s, 0);
        }
    }
    bool started() const { return pid_ > 0; }
    void signal(int sig) const {
        if (pid_ > 0) ::kill(pid_, sig);
    }
    std::string stdoutSoFar() const { return readText(out_); }
    /// Polls stdout until it contains `text` (true) or the child ends / `seconds` pass (false).
    bool waitForOutput(const std::string& text, double seconds) const {
        const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
        while (std::chrono::steady_clock::now() < end) {
            if (stdoutSoFar().find(text) != std::string::npos) return true;
            siginfo_t info{};
            if (::waitid(P_PID, id_t(pid_), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid_)
                return stdoutSoFar().find(text) != std::string::npos;  // it ended
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        return false;
    }
    ChildResult wait() {
        ChildResult r;
        if (pid_ <= 0) return r;
        int s = 0;
        ::waitpid(pid_, &s, 0);
        done_ = true;
        if (WIFEXITED(s)) r.code = WEXITSTATUS(s);
        if (WIFSIGNALED(s)) r.signal = WTERMSIG(s);
        r.out = readText(out_);
        r.err = readText(err_);
        return r;
    }

private:
    std::filesystem::path out_, err_;
    pid_t pid_ = -1;
    bool done_ = false;
};

/// Runs a tool to the end.
inline ChildResult runChild(const std::vector<std::string>& argv, const std::filesystem::path& dir,
                            const std::string& tag = "child") {
    Child c(argv, dir, tag);
    return c.wait();
}

/// A small tmpfs mounted at `dir` (needs root / CAP_SYS_ADMIN): a file system that
/// fills up. `skipReason` says why it is not there; unmounted and removed at the end.
class TinyFs {
public:
    explicit TinyFs(const std::filesystem::path& dir, const std::string& size = "64k") : dir_(dir) {
        std::error_code ec;
        std::filesystem::create_directories(dir, ec);
        if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0)
            mounted_ = true;
        else
            skipReason_ = std::string("cannot mount a tmpfs at ") + dir.string() + " (" + std::strerror(errno) +
                          "): disk-full tests need root or CAP_SYS_ADMIN";
    }
    TinyFs(const TinyFs&) = delete;
    TinyFs& operator=(const TinyFs&) = delete;
    ~TinyFs() {
        if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
    bool mounted() const { return mounted_; }
    const std::string& skipReason() const { return skipReason_; }
    const std::filesystem::path& dir() const { return dir_; }
    /// Fills the file system (a filler file) so that the next write fails with ENOSPC.
    void fill() const {
        std::ofstream os(dir_ / "filler", std::ios::binary);
        const std::string block(4096, 'x');
        for (int i = 0; i < 100000 && os; ++i) os.write(block.data(), std::streamsize(block.size()));
    }

private:
    std::filesystem::path dir_;
    bool mounted_ = false;
    std::string skipReason_;
};

/// Entries of `dir` other than `keep` (e.g. leftovers of a failed write); empty when absent.
inline std::vector<std::string> entriesOf(const std::filesystem::path& dir, const std::vector<std::string>& keep = {}) {
    std::vector<std::string> out;
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) return out;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
        const std::string n = e.path().filename().string();
        bool kept = false;
        for (const auto& k : keep) kept = kept || k == n;
        if (!kept) out.push_back(n);
    }
    return out;
}

}  // namespace wrinkle::test
