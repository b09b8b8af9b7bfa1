// `magcald field`: the World Magnetic Model's field at a place and date, as one CSV row.
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/wmm.hpp"
#include "magcald/io/wmm_file.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>

namespace magcald::cli {
namespace {

struct FieldArguments {
    double latitude_deg = 0.0;
    double longitude_deg = 0.0;
    double altitude_km = 0.0;
    std::string date;  // empty: today (UTC)
    std::string model;
    bool allow_outside_validity = false;
};

CLI::Validator date_text() {
    return CLI::Validator(
        // CLI11's validator signature: a validator may rewrite the text, this one does not.
        // cppcheck-suppress constParameter
        [](std::string& text) -> std::string {
            try {
                parse_decimal_year(text);
            } catch (const ParseError& e) {
                return e.what();
            }
            return {};
        },
        "YYYY-MM-DD|DECIMAL_YEAR");
}

std::string today_utc() {
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm utc{};
    gmtime_r(&now, &utc);
    return fmt::format("{:04}-{:02}-{:02}", utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday);
}

WmmModel load_model(const std::string& model_option) {
    return io::load_wmm_model(
        io::locate_wmm_file(io::wmm_file_candidates(model_option, std::getenv("MAGCALD_WMM_FILE"))));
}

WmmResult evaluate_for(const WmmModel& model, const FieldArguments& args, const std::string& date) {
    const GeodeticPosition position{
        .latitude_deg = args.latitude_deg, .longitude_deg = args.longitude_deg, .altitude_km = args.altitude_km};
    try {
        return evaluate(model, position, parse_decimal_year(date),
                        WmmOptions{.allow_outside_validity = args.allow_outside_validity});
    } catch (const WmmValidityError& e) {
        throw WmmValidityError(fmt::format("{} {}: {}; --allow-outside-validity extrapolates anyway",
                                           args.date.empty() ? "today" : "--date", date, e.what()));
    }
}

void print_field(const MagneticElements& e) {
    fmt::print("declination,inclination,horizontal,north,east,down,total\n");
    // No declination at a geographic pole: an empty field, as `apply` leaves an absent heading.
    const std::string declination = std::isnan(e.declination_deg) ? "" : format_fixed(e.declination_deg, 4);
    fmt::print("{},{},{},{},{},{},{}\n", declination, format_fixed(e.inclination_deg, 4),
               format_fixed(e.horizontal_nt, 1), format_fixed(e.north_nt, 1), format_fixed(e.east_nt, 1),
               format_fixed(e.down_nt, 1), format_fixed(e.total_nt, 1));
}

void run_field(const FieldArguments& args) {
    const WmmModel model = load_model(args.model);
    const std::string date = args.date.empty() ? today_utc() : args.date;
    const WmmResult result = evaluate_for(model, args, date);
    if (result.outside_validity) fmt::print(stderr, "magcald: warning: {}\n", result.warning);
    if (std::isnan(result.field.declination_deg)) {
        fmt::print(stderr,
                   "magcald: no declination at a geographic pole; north and east are along the meridian {} deg\n",
                   args.longitude_deg);
    }
    print_field(result.field);
}

}  // namespace

void add_field_command(CLI::App& app) {
    auto args = std::make_shared<FieldArguments>();
    CLI::App* command = app.add_subcommand(
        "field", "The Earth's field from the World Magnetic Model (WMM2025) at a place and date, as CSV: "
                 "declination,inclination (deg), horizontal,north,east,down,total (nT)");
    command->add_option("--latitude", args->latitude_deg, "geodetic latitude, degrees north")
        ->required()
        ->check(number_in_range(kWmmMinLatitudeDeg, kWmmMaxLatitudeDeg, "deg"));
    command->add_option("--longitude", args->longitude_deg, "longitude, degrees east (-180..360)")
        ->required()
        ->check(number_in_range(kWmmMinLongitudeDeg, kWmmMaxLongitudeDeg, "deg"));
    command->add_option("--altitude-km", args->altitude_km, "height above the WGS-84 ellipsoid, km (default 0)")
        ->check(number_in_range(kWmmMinAltitudeKm, kWmmMaxAltitudeKm, "km"));
    command->add_option("--date", args->date, "YYYY-MM-DD or a decimal year such as 2027.5 (default today, UTC)")
        ->check(date_text());
    command->add_option("--model", args->model,
                        "WMM coefficient file (default $MAGCALD_WMM_FILE, else the installed WMM2025.COF)");
    command->add_flag("--allow-outside-validity", args->allow_outside_validity,
                      "extrapolate a date outside the model's validity (with a warning) instead of refusing it");
    command->callback([args] { run_field(*args); });
}

}  // namespace magcald::cli
