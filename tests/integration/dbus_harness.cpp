#include "dbus_harness.hpp"

#include "magcald/service/dbus_object.hpp"
#include "magcald/io/demo_sim.hpp"
#include "test_paths.hpp"

#include <Eigen/Dense>
#include <fcntl.h>
#include <grp.h>
#include <fmt/core.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using service::kBusName;
using service::kInterface;
using service::kObjectPath;

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

void check(int r, const std::string& what) {
    if (r < 0) fail(fmt::format("{}: {}", what, std::strerror(-r)));
}

// RAII for sd_bus_error.
struct BusError {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    ~BusError() { sd_bus_error_free(&error); }
    std::string name() const { return error.name ? error.name : ""; }
    std::string message() const { return error.message ? error.message : ""; }
};

std::uint64_t monotonic_usec() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

}  // namespace

TempDir::TempDir() {
    std::string pattern = "/tmp/magcald-dbus-test-XXXXXX";
    if (!::mkdtemp(pattern.data())) fail("mkdtemp failed");
    path_ = pattern;
    ::chmod(path_.c_str(), 0755);
}

TempDir::~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
}

void write_text(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::trunc);
    out << text;
    if (!out) fail("cannot write " + path);
}

void append_text(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::app);
    out << text;
    if (!out) fail("cannot append to " + path);
}

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream buffer;
    buffer << in.rdbuf();
    return buffer.str();
}

bool exists(const std::string& path) {
    struct stat info {};
    return ::stat(path.c_str(), &info) == 0;
}

int occurrences(const std::string& text, const std::string& words) {
    int n = 0;
    for (std::size_t at = text.find(words); at != std::string::npos; at = text.find(words, at + 1)) ++n;
    return n;
}

Process::Process(std::vector<std::string> argv, const std::string& log_path,
                 const std::map<std::string, std::string>& env, int extra_fd_to_3) {
    pid_ = ::fork();
    if (pid_ < 0) fail("fork failed");
    if (pid_ == 0) {
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive a crashed test
        if (!log_path.empty()) {
            const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
            if (fd >= 0) {
                ::dup2(fd, STDOUT_FILENO);
                ::dup2(fd, STDERR_FILENO);
            }
        }
        if (extra_fd_to_3 >= 0) ::dup2(extra_fd_to_3, 3);
        for (const auto& [key, value] : env) ::setenv(key.c_str(), value.c_str(), 1);
        std::vector<char*> args;
        for (auto& a : argv) args.push_back(a.data());
        args.push_back(nullptr);
        ::execvp(args[0], args.data());
        std::fprintf(stderr, "exec %s: %s\n", args[0], std::strerror(errno));
        ::_exit(127);
    }
}

Process::~Process() {
    if (!running()) return;
    signal(SIGTERM);
    if (!wait(5s)) {
        signal(SIGKILL);
        wait(5s);
    }
}

void Process::signal(int signal_number) const {
    if (pid_ > 0) ::kill(pid_, signal_number);
}

bool Process::running() {
    if (status_) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
        status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return false;
    }
    return r == 0;
}

std::optional<int> Process::wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (running()) {
        if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
        std::this_thread::sleep_for(5ms);
    }
    return status_;
}

PrivateBus::PrivateBus(const std::string& config_file, const std::string& log_path, const std::string& listen)
    : config_file_(config_file), log_path_(log_path), listen_(listen) {
    start();
}

void PrivateBus::restart(std::chrono::milliseconds down) {
    if (listen_.empty()) fail("only a bus with a fixed address can be restarted");
    process_->signal(SIGKILL);
    process_->wait(5s);
    process_.reset();
    std::this_thread::sleep_for(down);
    start();
}

void PrivateBus::start() {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) fail("pipe failed");
    std::vector<std::string> argv{"dbus-daemon", "--config-file=" + config_file_, "--nofork", "--print-address=3"};
    if (!listen_.empty()) argv.push_back("--address=" + listen_);
    // The child gets the write end as fd 3 (dup2 clears CLOEXEC on the copy).
    process_ = std::make_unique<Process>(argv, log_path_, std::map<std::string, std::string>{}, fds[1]);
    ::close(fds[1]);
    std::string text;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (text.find('\n') == std::string::npos) {
        pollfd p{fds[0], POLLIN, 0};
        if (std::chrono::steady_clock::now() > deadline || ::poll(&p, 1, 100) < 0) break;
        char buffer[512];
        if (p.revents & (POLLIN | POLLHUP)) {
            const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
            if (n <= 0) break;
            text.append(buffer, static_cast<std::size_t>(n));
        }
    }
    ::close(fds[0]);
    if (text.find('\n') == std::string::npos)
        fail("dbus-daemon printed no address; its log: " + read_text(log_path_));
    address_ = text.substr(0, text.find('\n'));
}

std::string permissive_bus_config() {
    return R"(<!DOCTYPE busconfig PUBLIC "-//freedesktop//DTD D-Bus Bus Configuration 1.0//EN"
 "http://www.freedesktop.org/standards/dbus/1.0/busconfig.dtd">
<busconfig>
  <type>session</type>
  <listen>unix:tmpdir=/tmp</listen>
  <auth>EXTERNAL</auth>
  <policy context="default">
    <allow user="*"/>
    <allow own="*"/>
    <allow send_destination="*" eavesdrop="true"/>
    <allow eavesdrop="true"/>
  </policy>
</busconfig>
)";
}

std::string shell_quote(const std::string& text) {
    std::string out = "'";
    for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

CommandResult run_command(const std::string& command_line) {
    TempDir dir;
    const std::string err_path = dir.file("stderr");
    CommandResult result;
    FILE* pipe = ::popen((command_line + " 2>" + shell_quote(err_path)).c_str(), "r");
    if (!pipe) fail("popen failed: " + command_line);
    char buffer[4096];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.out.append(buffer, n);
    const int status = ::pclose(pipe);
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.err = read_text(err_path);
    return result;
}

Client::Client(const std::string& address) {
    sd_bus* raw = nullptr;
    check(sd_bus_new(&raw), "sd_bus_new");
    bus_.reset(raw);
    check(sd_bus_set_address(raw, address.c_str()), "sd_bus_set_address");
    check(sd_bus_set_bus_client(raw, 1), "sd_bus_set_bus_client");
    check(sd_bus_start(raw), "sd_bus_start " + address);
}

bool Client::name_has_owner(const std::string& name) {
    BusError error;
    sd_bus_message* raw = nullptr;
    const int r = sd_bus_call_method(bus(), "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus",
                                     "NameHasOwner", &error.error, &raw, "s", name.c_str());
    service::MessagePtr reply(raw);
    int has = 0;
    return r >= 0 && sd_bus_message_read(reply.get(), "b", &has) >= 0 && has;
}

double Client::get_double(const char* property) {
    BusError error;
    double value = 0;
    check(sd_bus_get_property_trivial(bus(), kBusName, kObjectPath, kInterface, property, &error.error, 'd', &value),
          fmt::format("get {} ({})", property, error.message()));
    return value;
}

std::uint64_t Client::get_u64(const char* property) {
    BusError error;
    std::uint64_t value = 0;
    check(sd_bus_get_property_trivial(bus(), kBusName, kObjectPath, kInterface, property, &error.error, 't', &value),
          fmt::format("get {} ({})", property, error.message()));
    return value;
}

bool Client::get_bool(const char* property) {
    BusError error;
    int value = 0;
    check(sd_bus_get_property_trivial(bus(), kBusName, kObjectPath, kInterface, property, &error.error, 'b', &value),
          fmt::format("get {} ({})", property, error.message()));
    return value != 0;
}

std::string Client::get_string(const char* property) {
    BusError error;
    char* value = nullptr;
    check(sd_bus_get_property_string(bus(), kBusName, kObjectPath, kInterface, property, &error.error, &value),
          fmt::format("get {} ({})", property, error.message()));
    std::string out = value;
    std::free(value);
    return out;
}

Eigen::Vector3d Client::get_field() {
    BusError error;
    sd_bus_message* raw = nullptr;
    check(sd_bus_get_property(bus(), kBusName, kObjectPath, kInterface, "Field", &error.error, &raw, "(ddd)"),
          "get Field " + error.message());
    service::MessagePtr reply(raw);
    Eigen::Vector3d f;
    check(sd_bus_message_read(reply.get(), "(ddd)", &f.x(), &f.y(), &f.z()), "read Field");
    return f;
}

std::array<std::int16_t, 3> Client::get_raw_field() {
    BusError error;
    sd_bus_message* raw = nullptr;
    check(sd_bus_get_property(bus(), kBusName, kObjectPath, kInterface, "RawField", &error.error, &raw, "(nnn)"),
          "get RawField " + error.message());
    service::MessagePtr reply(raw);
    std::array<std::int16_t, 3> r{};
    check(sd_bus_message_read(reply.get(), "(nnn)", &r[0], &r[1], &r[2]), "read RawField");
    return r;
}

Client::Sample Client::get_sample() {
    BusError error;
    sd_bus_message* raw = nullptr;
    check(sd_bus_call_method(bus(), kBusName, kObjectPath, kInterface, "GetSample", &error.error, &raw, ""),
          "GetSample " + error.message());
    service::MessagePtr reply(raw);
    Sample s;
    check(sd_bus_message_read(reply.get(), "(ddd)ddt", &s.field.x(), &s.field.y(), &s.field.z(), &s.heading,
                              &s.true_heading, &s.timestamp_usec),
          "read GetSample");
    return s;
}

std::string Client::set_calibration(const std::vector<double>& matrix, const std::vector<double>& offset,
                                    const std::string& method, std::string* message,
                                    const std::vector<std::pair<std::string, std::string>>& details) {
    sd_bus_message* raw = nullptr;
    check(sd_bus_message_new_method_call(bus(), &raw, kBusName, kObjectPath, kInterface, "SetCalibration"),
          "new SetCalibration");
    service::MessagePtr call(raw);
    check(sd_bus_message_append_array(call.get(), 'd', matrix.data(), matrix.size() * sizeof(double)), "append");
    check(sd_bus_message_append_array(call.get(), 'd', offset.data(), offset.size() * sizeof(double)), "append");
    check(sd_bus_message_append(call.get(), "s", method.c_str()), "append");
    check(sd_bus_message_open_container(call.get(), 'a', "{sv}"), "open a{sv}");
    for (const auto& [key, value] : details)
        check(sd_bus_message_append(call.get(), "{sv}", key.c_str(), "s", value.c_str()), "append detail");
    check(sd_bus_message_close_container(call.get()), "close a{sv}");
    BusError error;
    sd_bus_message* reply_raw = nullptr;
    sd_bus_call(bus(), call.get(), 0, &error.error, &reply_raw);
    service::MessagePtr reply(reply_raw);
    if (message) *message = error.message();
    return error.name();
}

std::string Client::reload_calibration(std::string* message) {
    BusError error;
    sd_bus_message* raw = nullptr;
    sd_bus_call_method(bus(), kBusName, kObjectPath, kInterface, "ReloadCalibration", &error.error, &raw, "");
    service::MessagePtr reply(raw);
    if (message) *message = error.message();
    return error.name();
}

std::string Client::read_raw(std::uint32_t count, std::vector<std::array<std::int16_t, 3>>* out, std::string* message,
                             std::uint64_t timeout_usec) {
    sd_bus_message* raw = nullptr;
    check(sd_bus_message_new_method_call(bus(), &raw, kBusName, kObjectPath, kInterface, "ReadRaw"), "new ReadRaw");
    service::MessagePtr call(raw);
    check(sd_bus_message_append(call.get(), "u", count), "append");
    BusError error;
    sd_bus_message* reply_raw = nullptr;
    sd_bus_call(bus(), call.get(), timeout_usec, &error.error, &reply_raw);
    service::MessagePtr reply(reply_raw);
    if (message) *message = error.message();
    if (!error.name().empty()) return error.name();
    check(sd_bus_message_enter_container(reply.get(), 'a', "(nnn)"), "enter a(nnn)");
    std::array<std::int16_t, 3> s{};
    int r = 0;
    while ((r = sd_bus_message_read(reply.get(), "(nnn)", &s[0], &s[1], &s[2])) > 0)
        if (out) out->push_back(s);
    check(r, "read a(nnn)");
    return "";
}

namespace {
struct WatchState {
    const Client::SignalHandler* handler = nullptr;
    std::vector<Client::PropertiesSignal>* collected = nullptr;
};

int on_properties_changed(sd_bus_message* m, void* userdata, sd_bus_error*) {
    auto* state = static_cast<WatchState*>(userdata);
    const char* interface = nullptr;
    if (sd_bus_message_read(m, "s", &interface) < 0) return 0;
    Client::PropertiesSignal signal;
    if (sd_bus_message_enter_container(m, 'a', "{sv}") < 0) return 0;
    while (sd_bus_message_enter_container(m, 'e', "sv") > 0) {
        const char* name = nullptr;
        if (sd_bus_message_read(m, "s", &name) < 0 || !name) return 0;
        signal.changed.emplace_back(name);
        std::uint64_t timestamp = 0;
        if (signal.changed.back() == "TimestampUSec" && sd_bus_message_read(m, "v", "t", &timestamp) >= 0)
            signal.timestamp_usec = timestamp;
        else
            sd_bus_message_skip(m, "v");
        sd_bus_message_exit_container(m);
    }
    if (state->handler) (*state->handler)(signal.changed);
    if (state->collected) state->collected->push_back(std::move(signal));
    return 0;
}
}  // namespace

void Client::watch_properties(std::chrono::milliseconds duration, const SignalHandler& on_signal) {
    WatchState state{&on_signal};
    sd_bus_slot* raw = nullptr;
    check(sd_bus_match_signal(bus(), &raw, kBusName, kObjectPath, "org.freedesktop.DBus.Properties",
                              "PropertiesChanged", on_properties_changed, &state),
          "AddMatch PropertiesChanged");
    service::SlotPtr slot(raw);
    const std::uint64_t end = monotonic_usec() + static_cast<std::uint64_t>(duration.count()) * 1000u;
    for (std::uint64_t now = monotonic_usec(); now < end; now = monotonic_usec()) {
        const int r = sd_bus_process(bus(), nullptr);
        check(r, "sd_bus_process");
        if (r == 0) sd_bus_wait(bus(), end - now);
    }
}

std::vector<Client::PropertiesSignal> Client::collect_signals(std::size_t count, std::chrono::milliseconds timeout) {
    std::vector<PropertiesSignal> collected;
    WatchState state{nullptr, &collected};
    sd_bus_slot* raw = nullptr;
    check(sd_bus_match_signal(bus(), &raw, kBusName, kObjectPath, "org.freedesktop.DBus.Properties",
                              "PropertiesChanged", on_properties_changed, &state),
          "AddMatch PropertiesChanged");
    service::SlotPtr slot(raw);
    const std::uint64_t end = monotonic_usec() + static_cast<std::uint64_t>(timeout.count()) * 1000u;
    for (std::uint64_t now = monotonic_usec(); now < end && collected.size() < count; now = monotonic_usec()) {
        const int r = sd_bus_process(bus(), nullptr);
        check(r, "sd_bus_process");
        if (r == 0) sd_bus_wait(bus(), end - now);
    }
    return collected;
}

bool wait_for_fresh_sample(Client& client, std::chrono::milliseconds timeout) {
    timespec now{};
    ::clock_gettime(CLOCK_REALTIME, &now);
    const auto after = static_cast<std::uint64_t>(now.tv_sec) * 1000000u + static_cast<std::uint64_t>(now.tv_nsec) / 1000u;
    return eventually([&] { return client.get_sample().timestamp_usec > after; }, timeout);
}

std::string signals_exceeding_rate(const std::vector<Client::PropertiesSignal>& signals, double rate_hz) {
    constexpr double kNewestSampleAgeSec = 0.2;
    std::vector<std::uint64_t> stamps;
    for (const auto& s : signals)
        if (s.timestamp_usec) stamps.push_back(*s.timestamp_usec);
    if (stamps.size() < 2) return fmt::format("only {} of {} signals carry TimestampUSec", stamps.size(), signals.size());
    for (std::size_t i = 1; i < stamps.size(); ++i)
        if (stamps[i] <= stamps[i - 1]) return fmt::format("signal {} announces an older or the same sample", i);
    const double span_sec = static_cast<double>(stamps.back() - stamps.front()) / 1e6;
    const double allowed = 1.0 + (span_sec + kNewestSampleAgeSec) * rate_hz;
    if (static_cast<double>(stamps.size()) <= allowed) return "";
    return fmt::format("{} signals announce samples spanning {:.3f} s: more than the {:.1f} that {} a second allow",
                       stamps.size(), span_sec, allowed, rate_hz);
}

std::string as_nobody(const std::function<std::string()>& body) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) fail("pipe failed");
    const pid_t pid = ::fork();
    if (pid < 0) fail("fork failed");
    if (pid == 0) {
        ::close(fds[0]);
        std::string result;
        if (::setgroups(0, nullptr) != 0 || ::setresgid(65534, 65534, 65534) != 0 ||
            ::setresuid(65534, 65534, 65534) != 0) {
            result = "cannot become nobody";
        } else {
            try {
                result = body();
            } catch (const std::exception& e) {
                result = std::string("exception: ") + e.what();
            }
        }
        [[maybe_unused]] auto n = ::write(fds[1], result.data(), result.size());
        ::_exit(0);
    }
    ::close(fds[1]);
    std::string result;
    char buffer[4096];
    ssize_t n = 0;
    while ((n = ::read(fds[0], buffer, sizeof buffer)) > 0) result.append(buffer, static_cast<std::size_t>(n));
    ::close(fds[0]);
    int status = 0;
    ::waitpid(pid, &status, 0);
    return result;
}

int open_fd_count(pid_t pid) {
    std::error_code error;
    int count = 0;
    for (auto it = std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", error);
         !error && it != std::filesystem::directory_iterator(); it.increment(error))
        ++count;
    return count;
}

long status_kb(pid_t pid, const std::string& field) {
    std::istringstream status(read_text("/proc/" + std::to_string(pid) + "/status"));
    for (std::string line; std::getline(status, line);)
        if (line.starts_with(field + ":")) return std::stol(line.substr(field.size() + 1));
    return -1;
}

std::string magcald_binary() { return magcald::test_paths::magcald_binary(); }
std::string dbus_test_config() { return magcald::test_paths::dbus_test_config(); }

std::string name_owner(Client& client, const std::string& name) {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    sd_bus_message* raw = nullptr;
    const int r = sd_bus_call_method(client.bus(), "org.freedesktop.DBus", "/org/freedesktop/DBus",
                                     "org.freedesktop.DBus", "GetNameOwner", &error, &raw, "s", name.c_str());
    sd_bus_error_free(&error);
    service::MessagePtr reply(raw);
    const char* owner = nullptr;
    if (r < 0 || sd_bus_message_read(reply.get(), "s", &owner) < 0 || !owner) return "";
    return owner;
}

bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
        if (condition()) return true;
        if (std::chrono::steady_clock::now() > deadline) return false;
        std::this_thread::sleep_for(10ms);
    }
}

DaemonOptions sim_options(std::string config_text, std::vector<std::string> initial_control) {
    DaemonOptions options;
    options.config_text = std::move(config_text);
    options.initial_control = std::move(initial_control);
    return options;
}

DaemonFixture::DaemonFixture(DaemonOptions options) : options_(std::move(options)) {
    write_config(options_.config_text);
    write_text(dir_.file("control"), "");
    for (const auto& line : options_.initial_control) control(line);
    std::string bus_config = options_.bus_config;
    if (bus_config.empty()) bus_config = dbus_test_config();
    bus_ = std::make_unique<PrivateBus>(bus_config, dir_.file("dbus.log"),
                                        options_.fixed_bus_address ? "unix:path=" + dir_.file("bus") : "");
    client_ = std::make_unique<Client>(bus_->address());
    start(options_.wait_running);
}

DaemonFixture::~DaemonFixture() {
    daemon_.reset();
    client_.reset();
    bus_.reset();
}

void DaemonFixture::write_config(const std::string& extra_lines) const {
    write_text(config_path(), extra_lines + "\n[Service]\nCalibrationPath=" + calibration_path() + "\n");
}

void DaemonFixture::control(const std::string& line) const { append_text(dir_.file("control"), line + "\n"); }

void DaemonFixture::start(bool wait_running) {
    auto env = options_.env;
    env["MAGCALD_SIM_CONTROL"] = dir_.file("control");
    std::vector<std::string> argv{magcald_binary(), "run", "--config", config_path(), "--bus", bus_->address()};
    if (!options_.device.empty()) argv.insert(argv.end(), {"--device", options_.device});
    if (options_.verbose) argv.emplace_back("--verbose");
    daemon_ = std::make_unique<Process>(argv, log_path(), env);
    if (!eventually([&] { return client_->name_has_owner(kBusName) || !daemon_->running(); }, 20s) ||
        !daemon_->running())
        fail("magcald did not take the bus name; its log:\n" + daemon_log());
    if (wait_running && !wait_for_state("running", 20s))
        fail("magcald did not reach State=running; its log:\n" + daemon_log());
}

int DaemonFixture::stop() {
    daemon_->signal(SIGTERM);
    auto code = daemon_->wait(10s);
    if (!code) fail("magcald did not exit within 10 s of SIGTERM");
    // The bus drops the name a moment after the process is gone.
    eventually([&] { return !client_->name_has_owner(kBusName); }, 5s);
    return *code;
}

void DaemonFixture::reload() { daemon_->signal(SIGHUP); }

bool DaemonFixture::wait_for_state(const std::string& state, std::chrono::milliseconds timeout) {
    return eventually([&] { return client_->get_string("State") == state; }, timeout);
}

std::string DaemonFixture::busctl() const { return "busctl --address=" + shell_quote(bus_->address()); }

ExactCalibration exact_demo_calibration(std::uint64_t seed) {
    io::DemoOptions options;
    options.seed = seed;
    auto sim = io::make_demo_sim(options);
    const auto& errors = sim->model().errors();
    const Eigen::Matrix3d inverse = errors.distortion.inverse();
    ExactCalibration cal;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) cal.matrix.push_back(inverse(r, c));
    for (int i = 0; i < 3; ++i) cal.offset.push_back(errors.offset_ut[i]);
    return cal;
}

double mean_heading(const std::vector<double>& headings) {
    double s = 0, c = 0;
    for (double h : headings) {
        s += std::sin(h * M_PI / 180.0);
        c += std::cos(h * M_PI / 180.0);
    }
    double mean = std::atan2(s, c) * 180.0 / M_PI;
    return mean < 0 ? mean + 360.0 : mean;
}

double heading_difference(double a, double b) {
    double d = std::fmod(a - b, 360.0);
    if (d > 180) d -= 360;
    if (d <= -180) d += 360;
    return d;
}

}  // namespace magcald::testing
