#include "magcald/cli/location_options.hpp"

#include "magcald/cli/options.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/utc_time.hpp"
#include "magcald/io/wmm_file.hpp"
#include "magcald/sys/clock.hpp"

#include <fmt/format.h>

#include <cstdlib>

namespace magcald::cli {

std::optional<GeodeticPosition> LocationArguments::position() const {
    if (!latitude_deg || !longitude_deg) return std::nullopt;
    return GeodeticPosition{.latitude_deg = *latitude_deg, .longitude_deg = *longitude_deg, .altitude_km = altitude_km};
}

void add_location_options(CLI::App& command, LocationArguments& args) {
    CLI::Option* latitude =
        command.add_option("--latitude", args.latitude_deg,
                           "where the readings are taken, geodetic latitude in degrees north: the fit scales to the "
                           "World Magnetic Model's field there and refuses readings far from it")
            ->check(number_in_range(kWmmMinLatitudeDeg, kWmmMaxLatitudeDeg, "deg"));
    CLI::Option* longitude = command.add_option("--longitude", args.longitude_deg, "longitude, degrees east (-180..360)")
                                 ->check(number_in_range(kWmmMinLongitudeDeg, kWmmMaxLongitudeDeg, "deg"));
    latitude->needs(longitude);
    longitude->needs(latitude);
    command.add_option("--altitude-km", args.altitude_km, "height above the WGS-84 ellipsoid, km (default 0)")
        ->check(number_in_range(kWmmMinAltitudeKm, kWmmMaxAltitudeKm, "km"))
        ->needs(latitude);
    command.add_option("--model", args.model,
                       "WMM coefficient file (default $MAGCALD_WMM_FILE, else the installed WMM2025.COF)")
        ->needs(latitude);
}

ExpectedField expected_field_today(const GeodeticPosition& position, const std::string& model_path,
                                   std::string_view how_to_name) {
    const WmmModel model = io::load_wmm_model(
        io::locate_wmm_file(io::wmm_file_candidates(model_path, std::getenv("MAGCALD_WMM_FILE")), how_to_name));
    const UtcDate today = utc_date(sys::realtime_usec());
    ExpectedField field;
    field.position = position;
    field.model_name = model.name;
    field.date = format_utc_date(today);
    try {
        const WmmResult result = evaluate(
            model, position,
            decimal_year_of_date(today.year, static_cast<int>(today.month), static_cast<int>(today.day)));
        field.total_ut = result.field.total_nt / 1000.0;
        field.inclination_deg = result.field.inclination_deg;
    } catch (const WmmRangeError& e) {
        throw Error(fmt::format("no expected field for {}: {}", field.date, e.what()));
    }
    return field;
}

std::string describe(const ExpectedField& field) {
    return fmt::format("{:.2f} uT at inclination {:.2f} deg ({} at latitude {} deg, longitude {} deg, altitude {} km "
                       "on {})",
                       field.total_ut, field.inclination_deg, field.model_name, field.position.latitude_deg,
                       field.position.longitude_deg, field.position.altitude_km, field.date);
}

}  // namespace magcald::cli
