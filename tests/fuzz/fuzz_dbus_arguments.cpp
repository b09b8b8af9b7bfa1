// The D-Bus methods' arguments (service/dbus_arguments and calibration_from_parts): a
// SetCalibration message with any matrix, offset, method and details of any type, and any
// ReadRaw count at any rate the config allows. What is taken must be what the file format
// and the daemon accept; nothing may crash or read out of bounds.
//
// The input is text, one directive a line, so seeds and regression inputs stay readable:
//   matrix N...            the "ad" matrix (any count; nan, inf, 0x1p-1074 are numbers too)
//   offset N...            the "ad" offset
//   method TEXT            the "s" method
//   TYPE KEY VALUE...      a detail: TYPE one of d s u i ad b as x (dd) (the last four are refused)
//   readraw COUNT RATE     a ReadRaw(COUNT) at SampleRate RATE Hz
// Other lines are ignored.
#include "fuzz_support.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/core/error.hpp"
#include "magcald/service/dbus_arguments.hpp"

#include <sys/socket.h>
#include <systemd/sd-bus.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace {

using magcald::fuzz::check;

// A started client bus on one end of a socket pair: sd-bus builds messages only for a bus,
// and nothing is ever sent on it.
sd_bus* message_bus() {
    static sd_bus* bus = [] {
        int fds[2];
        check(socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) == 0, "socketpair");
        sd_bus* b = nullptr;
        check(sd_bus_new(&b) >= 0, "sd_bus_new");
        check(sd_bus_set_fd(b, fds[0], fds[0]) >= 0, "sd_bus_set_fd");
        check(sd_bus_start(b) >= 0, "sd_bus_start");
        return b;  // both ends stay open for the process's life
    }();
    return bus;
}

struct MessageDeleter {
    void operator()(sd_bus_message* m) const { sd_bus_message_unref(m); }
};
using Message = std::unique_ptr<sd_bus_message, MessageDeleter>;

std::vector<double> numbers(std::istringstream& words) {
    std::vector<double> out;
    std::string word;
    while (words >> word) out.push_back(std::strtod(word.c_str(), nullptr));
    return out;
}

// The rest of the line, as a D-Bus string can carry it: up to the first NUL byte.
std::string rest_of(std::istringstream& words) {
    std::string rest;
    std::getline(words >> std::ws, rest);
    return rest.substr(0, rest.find('\0'));
}

struct Input {
    std::vector<double> matrix;
    std::vector<double> offset;
    std::string method;
    std::vector<std::string> details;  // "TYPE KEY VALUE..." lines, in order
    std::vector<std::pair<std::uint32_t, double>> reads;
};

Input parse_input(std::string_view text) {
    Input in;
    std::istringstream lines{std::string(text)};
    std::string line;
    while (std::getline(lines, line)) {
        std::istringstream words(line);
        std::string directive;
        words >> directive;
        if (directive == "matrix") {
            in.matrix = numbers(words);
        } else if (directive == "offset") {
            in.offset = numbers(words);
        } else if (directive == "method") {
            in.method = rest_of(words);
        } else if (directive == "readraw") {
            const std::vector<double> v = numbers(words);
            if (v.size() == 2 && v[0] >= 0 && v[0] <= 4294967295.0)
                in.reads.emplace_back(static_cast<std::uint32_t>(v[0]), v[1]);
        } else if (!directive.empty()) {
            in.details.push_back(line);
        }
    }
    return in;
}

int append_array(sd_bus_message* m, const std::vector<double>& values) {
    return sd_bus_message_append_array(m, 'd', values.data(), values.size() * sizeof(double));
}

// One detail as a dict entry with a variant of the line's type; < 0 when sd-bus itself
// refuses to build it (invalid UTF-8, an unknown type word): such a message never arrives.
int append_detail(sd_bus_message* m, const std::string& line) {
    std::istringstream words(line);
    std::string type;
    std::string key;
    words >> type >> key;
    int r = sd_bus_message_open_container(m, 'e', "sv");
    if (r >= 0) r = sd_bus_message_append(m, "s", key.c_str());
    if (r < 0) return r;
    if (type == "d" || type == "x" || type == "u" || type == "i" || type == "b") {
        const std::vector<double> v = numbers(words);
        const double value = v.empty() ? 0.0 : v[0];
        if (type == "d") r = sd_bus_message_append(m, "v", "d", value);
        // Out-of-range doubles become 0 here: converting them is undefined behaviour in C++.
        const bool fits = std::isfinite(value) && std::abs(value) < 9e18;
        const auto whole = fits ? static_cast<std::int64_t>(value) : 0;
        if (type == "x") r = sd_bus_message_append(m, "v", "x", whole);
        if (type == "u") r = sd_bus_message_append(m, "v", "u", static_cast<std::uint32_t>(whole));
        if (type == "i") r = sd_bus_message_append(m, "v", "i", static_cast<std::int32_t>(whole));
        if (type == "b") r = sd_bus_message_append(m, "v", "b", static_cast<int>(whole != 0));
    } else if (type == "s") {
        r = sd_bus_message_append(m, "v", "s", rest_of(words).c_str());
    } else if (type == "ad") {
        r = sd_bus_message_open_container(m, 'v', "ad");
        if (r >= 0) r = append_array(m, numbers(words));
        if (r >= 0) r = sd_bus_message_close_container(m);
    } else if (type == "as") {
        r = sd_bus_message_append(m, "v", "as", 1, rest_of(words).c_str());
    } else if (type == "(dd)") {
        const std::vector<double> v = numbers(words);
        r = sd_bus_message_append(m, "v", "(dd)", v.empty() ? 0.0 : v[0], v.size() < 2 ? 0.0 : v[1]);
    } else {
        return -EINVAL;
    }
    if (r >= 0) r = sd_bus_message_close_container(m);
    return r;
}

Message set_calibration_message(const Input& in) {
    sd_bus_message* raw = nullptr;
    if (sd_bus_message_new_method_call(message_bus(), &raw, "org.magcald.Magnetometer1", "/org/magcald/Magnetometer1",
                                       "org.magcald.Magnetometer1", "SetCalibration") < 0)
        return nullptr;
    Message m(raw);
    int r = append_array(m.get(), in.matrix);
    if (r >= 0) r = append_array(m.get(), in.offset);
    if (r >= 0) r = sd_bus_message_append(m.get(), "s", in.method.c_str());
    if (r >= 0) r = sd_bus_message_open_container(m.get(), 'a', "{sv}");
    for (const std::string& detail : in.details)
        if (r >= 0) r = append_detail(m.get(), detail);
    if (r >= 0) r = sd_bus_message_close_container(m.get());
    if (r >= 0) r = sd_bus_message_seal(m.get(), 1, 0);
    if (r >= 0) r = sd_bus_message_rewind(m.get(), 1);
    return r >= 0 ? std::move(m) : nullptr;
}

void check_set_calibration(const Input& in) {
    const Message m = set_calibration_message(in);
    if (!m) return;
    magcald::service::SetCalibrationArguments args;
    sd_bus_error error = SD_BUS_ERROR_NULL;
    const int r = magcald::service::read_set_calibration_arguments(m.get(), args, &error);
    const bool named_error = sd_bus_error_is_set(&error);
    sd_bus_error_free(&error);
    if (r < 0) {
        check(r != 0, "a refusal without an error code");
        return;
    }
    check(!named_error, "an error set on a message that was read");
    check(args.matrix.size() == in.matrix.size() && args.offset_ut.size() == in.offset.size(),
          "an array was not read whole");
    check(args.method == in.method, "the method was not read as sent");
    check(args.keys.size() <= magcald::service::kMaxCalibrationKeys, "more details taken than allowed");
    magcald::Calibration cal;
    try {
        cal = magcald::calibration_from_parts(args.matrix, args.offset_ut, args.method, args.keys);
    } catch (const magcald::ParseError&) {
        return;  // InvalidArgs with the reason
    }
    // Taken: exactly the numbers sent, a calibration the file accepts, and its file reads back.
    for (int i = 0; i < 9; ++i)
        check(cal.matrix(i / 3, i % 3) == in.matrix[static_cast<std::size_t>(i)], "the matrix was changed");
    for (int i = 0; i < 3; ++i) check(cal.offset_ut[i] == in.offset[static_cast<std::size_t>(i)], "the offset was changed");
    try {
        magcald::validate_calibration_values(cal.matrix, cal.offset_ut);
    } catch (const magcald::ParseError&) {
        check(false, "SetCalibration took values the validation refuses");
    }
    const std::string text = magcald::format_calibration(cal);
    const magcald::Calibration again = magcald::parse_calibration(text, "SetCalibration");
    check(magcald::format_calibration(again) == text, "a taken calibration does not survive its file");
}

void check_read_raw(std::uint32_t count, double rate_hz) {
    if (!(rate_hz >= 0.1 && rate_hz <= 75)) return;  // SampleRate's range (the config refuses others)
    if (magcald::service::read_raw_count_refusal(count, rate_hz)) return;
    check(count >= 1 && count <= magcald::service::kMaxReadRawCount, "ReadRaw took a count out of range");
    check(count / rate_hz <= magcald::service::kMaxReadRawSeconds, "ReadRaw took a read longer than allowed");
    const std::uint64_t timeout = magcald::service::read_raw_timeout_usec(count, rate_hz);
    check(timeout >= 2'000'000 && timeout <= 122'000'000, "a ReadRaw timeout outside 2..122 s");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size > 64 * 1024) return 0;  // a D-Bus message is bounded too; keep the runs fast
    const Input in = parse_input(magcald::fuzz::as_text(data, size));
    check_set_calibration(in);
    for (const auto& [count, rate] : in.reads) check_read_raw(count, rate);
    return 0;
}
