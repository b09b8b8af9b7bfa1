// The harness of the D-Bus integration tests: a private dbus-daemon (a config that mirrors
// the installed policy), the real `magcald run` on it, an sd-bus client, busctl, and the
// simulator's control channel. Everything a test starts is killed when the test ends.
#pragma once

#include "magcald/service/sd_handles.hpp"

#include <Eigen/Core>
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace magcald::testing {

// A temporary directory, removed with everything in it.
class TempDir {
public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::string& path() const { return path_; }
    std::string file(const std::string& name) const { return path_ + "/" + name; }

private:
    std::string path_;
};

void write_text(const std::string& path, const std::string& text);
void append_text(const std::string& path, const std::string& text);
std::string read_text(const std::string& path);
bool exists(const std::string& path);
// How many times `words` occur in `text` (a log: how often a line was said).
int occurrences(const std::string& text, const std::string& words);

// A child process; SIGTERM then SIGKILL when it goes out of scope.
class Process {
public:
    // argv[0] is the program (looked up in PATH). stdout and stderr go to `log_path`
    // (appended) unless empty. `env` entries are added to (or override) the environment.
    Process(std::vector<std::string> argv, const std::string& log_path,
            const std::map<std::string, std::string>& env = {}, int extra_fd_to_3 = -1);
    ~Process();
    Process(const Process&) = delete;
    Process& operator=(const Process&) = delete;

    pid_t pid() const { return pid_; }
    void signal(int signal_number) const;
    // Waits for the exit; the exit code, or 128+signal; nullopt on timeout.
    std::optional<int> wait(std::chrono::milliseconds timeout);
    bool running();

private:
    pid_t pid_ = -1;
    std::optional<int> status_;
};

// dbus-daemon --nofork --print-address with a config file.
class PrivateBus {
public:
    // `listen`: a fixed address (unix:path=...) instead of the config's, so the bus can be
    // stopped and started again where clients reconnect.
    PrivateBus(const std::string& config_file, const std::string& log_path, const std::string& listen = "");
    const std::string& address() const { return address_; }
    // Kills the dbus-daemon (every connection drops) and starts it again on the same address,
    // `down` later; only for a bus with a fixed `listen` address.
    void restart(std::chrono::milliseconds down = std::chrono::milliseconds(0));

private:
    void start();

    std::string config_file_;
    std::string log_path_;
    std::string listen_;
    std::unique_ptr<Process> process_;
    std::string address_;
};

// The config file text of a permissive bus (anyone may send anything): to reach the
// daemon's own sender check past the policy.
std::string permissive_bus_config();

struct CommandResult {
    int exit_code = -1;
    std::string out;
    std::string err;
};
// Runs a shell command line, capturing stdout and stderr.
CommandResult run_command(const std::string& command_line);
std::string shell_quote(const std::string& text);

// The daemon's service, object path and interface, as busctl takes them.
inline const std::string kObject = "org.magcald.Magnetometer1 /org/magcald/Magnetometer1 org.magcald.Magnetometer1";
// A command prefix for an unprivileged caller: user nobody, group nogroup, no supplementary groups.
inline const std::string kAsNobody = "setpriv --reuid=nobody --regid=nogroup --clear-groups ";

// An sd-bus client connection to an address.
class Client {
public:
    explicit Client(const std::string& address);
    sd_bus* bus() const { return bus_.get(); }

    bool name_has_owner(const std::string& name);
    double get_double(const char* property);
    std::string get_string(const char* property);
    std::uint64_t get_u64(const char* property);
    bool get_bool(const char* property);
    Eigen::Vector3d get_field();
    std::array<std::int16_t, 3> get_raw_field();

    struct Sample {
        Eigen::Vector3d field;
        double heading = 0, true_heading = 0;
        std::uint64_t timestamp_usec = 0;
    };
    Sample get_sample();

    // Calls a method; returns the D-Bus error name ("" on success) and fills `message`.
    // SetCalibration with DETAILS as text values (the calibration file's keys).
    std::string set_calibration(const std::vector<double>& matrix, const std::vector<double>& offset,
                                const std::string& method, std::string* message = nullptr,
                                const std::vector<std::pair<std::string, std::string>>& details = {});
    std::string reload_calibration(std::string* message = nullptr);
    std::string read_raw(std::uint32_t count, std::vector<std::array<std::int16_t, 3>>* out,
                         std::string* message = nullptr, std::uint64_t timeout_usec = 30'000'000);

    // Processes the connection for `duration`, calling on_signal for each PropertiesChanged
    // of the magcald object with the names of the changed properties.
    using SignalHandler = std::function<void(const std::vector<std::string>& changed)>;
    void watch_properties(std::chrono::milliseconds duration, const SignalHandler& on_signal);
    // One PropertiesChanged as received: the names it announces and, when it carries one, the
    // TimestampUSec of the sample it announces (the daemon's own time of that sample).
    struct PropertiesSignal {
        std::vector<std::string> changed;
        std::optional<std::uint64_t> timestamp_usec;
    };
    // Receives PropertiesChanged until `count` have come or `timeout` has passed.
    std::vector<PropertiesSignal> collect_signals(std::size_t count, std::chrono::milliseconds timeout);

private:
    service::BusPtr bus_;
};

// The unique name owning `name` on the client's bus; "" when nobody does (or the bus fails).
std::string name_owner(Client& client, const std::string& name);

// Runs `body` in a child process as user nobody, group nogroup, no supplementary groups
// (it must open its own bus connection) and returns what body returned.
std::string as_nobody(const std::function<std::string()>& body);

// Where the magcald binary is, and the test config files.
std::string magcald_binary();
std::string dbus_test_config();

struct DaemonOptions {
    std::string device = "sim";      // --device; empty: none, the config's Device= is used
    std::string config_text;          // extra [Sensor]/[Compass]/[Service] lines; CalibrationPath is added
    std::vector<std::string> initial_control;  // control lines written before the start
    std::map<std::string, std::string> env;
    std::string bus_config;           // empty: dbus-test.conf
    bool fixed_bus_address = false;   // the bus listens on a path in the temp dir (restartable)
    bool wait_running = true;         // the constructor waits for State=running
    bool verbose = false;             // --verbose: the daemon logs its debug lines (every retry) too
};

DaemonOptions sim_options(std::string config_text, std::vector<std::string> initial_control = {});

// A private bus and `magcald run --device sim --bus ADDRESS` on it, with its config,
// calibration path and sim control file in a temp dir.
class DaemonFixture {
public:
    explicit DaemonFixture(DaemonOptions options = {});
    ~DaemonFixture();

    // Starts (again) the daemon and waits until it owns the name and, if asked, runs.
    void start(bool wait_running = true);
    // SIGTERM and wait; returns the exit code.
    int stop();
    void reload();  // SIGHUP

    const std::string& address() const { return bus_->address(); }
    PrivateBus& bus() { return *bus_; }
    Client& client() { return *client_; }
    Process& daemon() { return *daemon_; }
    const TempDir& dir() const { return dir_; }
    std::string config_path() const { return dir_.file("magcald.conf"); }
    std::string calibration_path() const { return dir_.file("calibration.conf"); }
    std::string log_path() const { return dir_.file("magcald.log"); }
    std::string daemon_log() const { return read_text(log_path()); }
    void write_config(const std::string& extra_lines) const;
    void control(const std::string& line) const;  // one line to the sim's control file

    // Polls until the property State equals `state`; false on timeout.
    bool wait_for_state(const std::string& state, std::chrono::milliseconds timeout);
    // A busctl command line against this bus (add arguments after it).
    std::string busctl() const;

private:
    DaemonOptions options_;
    TempDir dir_;
    std::unique_ptr<PrivateBus> bus_;
    std::unique_ptr<Client> client_;
    std::unique_ptr<Process> daemon_;
};

// What a process holds: its open descriptors and its resident memory (VmRSS, VmHWM in kB).
int open_fd_count(pid_t pid);
long status_kb(pid_t pid, const std::string& field);

// Polls `condition` every 10 ms until it holds or `timeout` passes.
bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout);

// The calibration that exactly undoes the demo simulator's sensor (seed `seed`): row-major
// matrix A^-1 and offset (uT), from the same seeded model the daemon's sim uses.
struct ExactCalibration {
    std::vector<double> matrix;
    std::vector<double> offset;
};
ExactCalibration exact_demo_calibration(std::uint64_t seed = 1);

// Waits until the daemon has published a sample taken after this call (CLOCK_REALTIME, the
// clock of TimestampUSec): what the daemon was told before is in every sample from then on.
bool wait_for_fresh_sample(Client& client, std::chrono::milliseconds timeout);

// Checks signals against a rate limit on the samples' own timestamps, not on when they were
// received: emissions are at least 1/rate apart and each carries a sample no newer than its
// emission, so n signals whose samples span T seconds need T >= (n - 1)/rate - age, with age how
// old the newest sample may be when it goes out (0.2 s: a loaded machine). Returns a failure
// message, empty when the signals keep to the rate.
std::string signals_exceeding_rate(const std::vector<Client::PropertiesSignal>& signals, double rate_hz);

// Circular mean of headings in degrees, [0, 360).
double mean_heading(const std::vector<double>& headings);
// Smallest signed difference a - b in degrees, (-180, 180].
double heading_difference(double a, double b);

}  // namespace magcald::testing
