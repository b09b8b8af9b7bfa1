// `magcald apply`: a calibration applied to raw samples, giving the corrected field and heading.
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/sample_csv.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/files.hpp"

#include <fmt/core.h>

#include <cstdio>
#include <memory>

namespace magcald::cli {
namespace {

struct ApplyArguments {
    std::string calibration;
    std::string input;
    std::string output;  // empty: stdout
};

// One output row: corrected x, y, z (uT), |corrected|, heading (empty where there is none).
std::string corrected_row(const Calibration& cal, const Sample& sample) {
    const Eigen::Vector3d field = apply_calibration(cal, counts_to_microtesla(sample.raw, cal.gain_lsb_per_gauss));
    const std::optional<double> heading = heading_degrees(field.x(), field.y());
    return fmt::format("{},{},{},{},{}\n", format_fixed(field.x()), format_fixed(field.y()), format_fixed(field.z()),
                       format_fixed(field.norm()), heading ? format_heading(*heading) : std::string{});
}

void run_apply(const ApplyArguments& args) {
    const Calibration cal = io::load_calibration(args.calibration);
    const SampleCsv csv = parse_sample_csv(io::read_file(args.input, io::kMaxSampleCsvBytes), args.input);
    if (csv.saturated_rows_skipped > 0) {
        fmt::print(stderr, "magcald: {}: skipped {} rows with -4096 (saturated)\n", args.input,
                   csv.saturated_rows_skipped);
    }
    std::string out = "x,y,z,magnitude,heading\n";
    for (const Sample& sample : csv.samples) out += corrected_row(cal, sample);
    write_output(args.output.empty() ? "-" : args.output, out);
}

}  // namespace

void add_apply_command(CLI::App& app) {
    auto args = std::make_shared<ApplyArguments>();
    CLI::App* command = app.add_subcommand(
        "apply", "Correct raw samples with a calibration: CSV x,y,z,magnitude,heading (uT, degrees)");
    command->add_option("--calibration", args->calibration, "calibration file (from `magcald fit`)")->required();
    command->add_option("--input", args->input, "raw sample CSV (x,y,z counts; other columns ignored)")->required();
    command->add_option("--output", args->output, "CSV to write (atomically); - or none: standard output");
    command->callback([args] { run_apply(*args); });
}

}  // namespace magcald::cli
