// A pseudo-terminal harness for `magcald calibrate`: runs the real binary on a pty (forkpty),
// sends keys, waits for prompts, and plays the user's hands on the simulated brick by writing
// commands to the simulator's control file (MAGCALD_SIM_CONTROL).
#pragma once

#include "cli_fixture.hpp"

#include "magcald/core/calibration.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/io/demo_sim.hpp"
#include "test_paths.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace magcald::test {

class PtySession {
public:
    // The program wraps its text to the terminal's width: 250 columns unless told, so that a
    // test can wait for a whole message (with a temporary path in it) on one line.
    PtySession(const std::vector<std::string>& args, const std::vector<std::string>& env,
               unsigned short columns = 250) {
        std::vector<std::string> argv_strings{magcald::test_paths::magcald_binary()};
        argv_strings.insert(argv_strings.end(), args.begin(), args.end());
        std::vector<char*> argv;
        for (std::string& s : argv_strings) argv.push_back(s.data());
        argv.push_back(nullptr);
        winsize size{40, columns, 0, 0};
        child_ = ::forkpty(&master_, nullptr, nullptr, &size);
        if (child_ < 0) throw std::runtime_error("forkpty failed");
        if (child_ == 0) {
            for (const std::string& entry : env) ::putenv(const_cast<char*>(entry.c_str()));
            ::execv(argv[0], argv.data());
            ::_exit(127);
        }
    }
    ~PtySession() {
        if (!exited_) {
            ::kill(child_, SIGKILL);
            ::waitpid(child_, nullptr, 0);
        }
        ::close(master_);
    }
    PtySession(const PtySession&) = delete;
    PtySession& operator=(const PtySession&) = delete;

    void send(const std::string& keys) {
        if (::write(master_, keys.data(), keys.size()) != static_cast<ssize_t>(keys.size())) {
            throw std::runtime_error("write to the pty failed");
        }
    }

    // Reads until `text` appears after the cursor, then moves the cursor past it. False on
    // timeout or when the program ended without printing it.
    bool wait_for(const std::string& text, std::chrono::seconds timeout = std::chrono::seconds(30)) {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        while (true) {
            const auto found = output_.find(text, cursor_);
            if (found != std::string::npos) {
                cursor_ = found + text.size();
                return true;
            }
            if (std::chrono::steady_clock::now() > deadline || !pump(100)) return false;
        }
    }

    // Reads what the program prints for `duration` (a pace for scripted hands: the program
    // never blocks on a full terminal meanwhile).
    void read_for(std::chrono::milliseconds duration) {
        const auto deadline = std::chrono::steady_clock::now() + duration;
        while (std::chrono::steady_clock::now() < deadline) {
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
            if (!pump(static_cast<int>(std::max<long>(1, left.count())))) return;
        }
    }
    bool printed(const std::string& text) const { return output_.find(text, cursor_) != std::string::npos; }

    // Waits for the program to end, reading what it still prints; its exit code (-1: signal).
    int wait_exit(std::chrono::seconds timeout = std::chrono::seconds(30)) {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        while (pump(100) && std::chrono::steady_clock::now() < deadline) {
        }
        int status = 0;
        while (std::chrono::steady_clock::now() < deadline) {
            if (::waitpid(child_, &status, WNOHANG) == child_) {
                exited_ = true;
                return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        return -1;
    }

    // The slave's terminal settings, as the program left them.
    termios terminal_settings() const {
        termios t{};
        ::tcgetattr(master_, &t);
        return t;
    }
    pid_t pid() const { return child_; }
    const std::string& output() const { return output_; }
    std::string since_cursor() const { return output_.substr(cursor_); }

private:
    // False once the pty is closed (the program ended).
    bool pump(int timeout_ms) {
        pollfd p{master_, POLLIN, 0};
        if (::poll(&p, 1, timeout_ms) <= 0) return true;
        char buffer[4096];
        const ssize_t got = ::read(master_, buffer, sizeof buffer);
        if (got <= 0) return false;
        output_.append(buffer, static_cast<std::size_t>(got));
        return true;
    }

    int master_ = -1;
    pid_t child_ = -1;
    bool exited_ = false;
    std::string output_;
    std::size_t cursor_ = 0;
};

// The user's hands: appends a command line to the simulator's control file.
inline void sim_command(const std::string& control_path, const std::string& line) {
    std::ofstream out(control_path, std::ios::app);
    out << line << "\n";
}

// A `magcald calibrate` run on the simulator in a temporary folder: the control file the
// hands write to, and the command line. No daemon is looked for on the system bus: the tests
// must not meet a real one.
class CalibrateOnSimTest : public CliTest {
protected:
    explicit CalibrateOnSimTest(int default_samples) : default_samples_(default_samples) {}
    void SetUp() override {
        CliTest::SetUp();
        control_ = path("control");
        std::ofstream(control_).close();
    }
    // --samples defaults to the fixture's (0: its default).
    std::vector<std::string> args(const std::string& method, std::vector<std::string> extra = {},
                                  int samples = 0) const {
        std::vector<std::string> a{"calibrate", "--method", method, "--device", "sim", "--output", path("cal.conf"),
                                   "--bus", "unix:path=" + path("no-bus"), "--samples",
                                   std::to_string(samples > 0 ? samples : default_samples_)};
        a.insert(a.end(), extra.begin(), extra.end());
        return a;
    }
    void hands(const std::string& line) const { sim_command(control_, line); }

    std::string control_;

private:
    int default_samples_;
};

// The user's hands in the free rotation: `count` orientations, uniform over all of them (yaw and
// roll uniform, pitch with the cosine density), as the simulator's orient commands.
inline std::vector<std::string> scripted_orientations(int count, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> turn(-180.0, 180.0), sine(-1.0, 1.0);
    std::vector<std::string> lines;
    for (int i = 0; i < count; ++i) {
        const double roll = turn(rng), pitch = std::asin(sine(rng)) * 180.0 / std::numbers::pi, yaw = turn(rng);
        lines.push_back("orient " + std::to_string(roll) + " " + std::to_string(pitch) + " " + std::to_string(yaw));
    }
    return lines;
}

// What the terminal shows once carriage returns and erase-line codes have done their work:
// the transcript a person would read.
inline std::string screen_text(const std::string& raw) {
    std::string out, line;
    for (std::size_t i = 0; i < raw.size(); ++i) {
        const char c = raw[i];
        if (c == '\x1b' && i + 2 < raw.size() && raw[i + 1] == '[') {
            std::size_t j = i + 2;
            while (j < raw.size() && !std::isalpha(static_cast<unsigned char>(raw[j]))) ++j;
            if (j < raw.size() && raw[j] == 'K') line.clear();  // only "\r\x1b[K" is used
            i = j;
        } else if (c == '\r') {
            if (i + 1 < raw.size() && raw[i + 1] == '\n') continue;
        } else if (c == '\n') {
            out += line + "\n";
            line.clear();
        } else {
            line += c;
        }
    }
    return out + line;
}

// RMS heading error of a calibration on the demo simulator built from `options` (seed and
// sensor error sizes), level, every 5 degrees, from noise-free readings: the calibration's own
// error, not the noise of one reading.
inline double demo_sim_heading_rms_error(const Calibration& cal, const io::DemoOptions& options) {
    auto sim = io::make_demo_sim(options);
    sim::SensorModel& model = sim->model();
    double sum_sq = 0;
    int n = 0;
    for (double heading = 0; heading < 360; heading += 5, ++n) {
        model.set_orientation(sim::level_orientation(heading));
        const Eigen::Vector3d corrected = apply_calibration(cal, counts_to_microtesla(model.ideal_counts(), model.gain()));
        const double measured = heading_degrees(corrected.x(), corrected.y()).value_or(1e9);
        const double error = std::remainder(measured - heading, 360.0);
        sum_sq += error * error;
    }
    return std::sqrt(sum_sq / n);
}

// The same on the demo simulator's default sensor with `seed`.
inline double demo_sim_heading_rms_error(const Calibration& cal, std::uint64_t seed) {
    io::DemoOptions options;
    options.seed = seed;
    return demo_sim_heading_rms_error(cal, options);
}

}  // namespace magcald::test
