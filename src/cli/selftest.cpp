// `magcald selftest`: the datasheet's positive/negative bias self-test, PASS or FAIL.
#include "magcald/chip/sensor.hpp"
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/io/device_opener.hpp"

#include <fmt/core.h>

#include <cmath>
#include <memory>

namespace magcald::cli {
namespace {

std::string format_count(double counts) { return std::isnan(counts) ? "-4096" : fmt::format("{:.0f}", counts); }

void print_result(const chip::Hmc5883l::SelfTestResult& result) {
    fmt::print("self-test at gain code {} ({} LSB/G): pass limits {:.0f}..{:.0f} counts (positive bias), "
               "-{:.0f}..-{:.0f} (negative bias)\n",
               static_cast<unsigned>(result.gain), chip::Hmc5883l::gain_lsb_per_gauss(result.gain), result.low_limit,
               result.high_limit, result.high_limit, result.low_limit);
    fmt::print("{:>4} {:>9} {:>9}\n", "axis", "positive", "negative");
    constexpr std::array<const char*, 3> kAxisNames{"X", "Y", "Z"};
    for (std::size_t axis = 0; axis < 3; ++axis) {
        fmt::print("{:>4} {:>9} {:>9}\n", kAxisNames[axis], format_count(result.axes[axis].positive),
                   format_count(result.axes[axis].negative));
    }
    fmt::print("{}: {}\n", result.passed ? "PASS" : "FAIL", result.summary);
}

void run_selftest(const DeviceOptions& options) {
    chip::Sensor sensor = chip::Sensor::open(io::open_i2c_device(options.path, static_cast<std::uint8_t>(options.address)));
    chip::Hmc5883l& chip = sensor.driver();
    chip.configure(chip::Hmc5883l::Settings{});
    const chip::Hmc5883l::SelfTestResult result = chip.self_test();
    print_result(result);
    // A failed test is a verdict, not an error: already printed, so exit 1 without another message.
    if (!result.passed) throw CLI::RuntimeError(1);
}

}  // namespace

void add_selftest_command(CLI::App& app) {
    auto options = std::make_shared<DeviceOptions>();
    CLI::App* command = app.add_subcommand(
        "selftest", "Run the chip's bias self-test against the datasheet limits; exit 0 on PASS, 1 on FAIL");
    add_device_options(*command, *options);
    command->callback([options] { run_selftest(*options); });
}

}  // namespace magcald::cli
