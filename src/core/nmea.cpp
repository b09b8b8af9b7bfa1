#include "magcald/core/nmea.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/heading.hpp"

#include <fmt/format.h>

#include <array>
#include <cctype>
#include <cmath>
#include <utility>

namespace magcald {
namespace {

constexpr std::array<std::pair<NmeaSentence, std::string_view>, 5> kNames{{
    {NmeaSentence::Hdg, "HDG"},
    {NmeaSentence::Hdm, "HDM"},
    {NmeaSentence::Hdt, "HDT"},
    {NmeaSentence::Rot, "ROT"},
    {NmeaSentence::Xdr, "XDR"},
}};

// One decimal, and never "-0.0" (a listener may parse the sign as a direction).
std::string tenths(double value) {
    const double rounded = std::round(value * 10.0) / 10.0;
    return fmt::format("{:.1f}", rounded == 0.0 ? 0.0 : rounded);
}

std::string body_of(NmeaSentence sentence, const NmeaReading& r, std::string_view talker) {
    const std::string heading = fmt::format("{:.1f}", heading_to_tenth(r.magnetic_heading_deg));
    switch (sentence) {
        case NmeaSentence::Hdg: {
            // The calibration has already removed the deviation: its fields stay empty
            // ("0.0,E" would claim a deviation table we do not have).
            if (!r.variation_deg) return fmt::format("{}HDG,{},,,,", talker, heading);
            const double v = *r.variation_deg;
            return fmt::format("{}HDG,{},,,{},{}", talker, heading, tenths(std::abs(v)), v < 0 ? 'W' : 'E');
        }
        case NmeaSentence::Hdm: return fmt::format("{}HDM,{},M", talker, heading);
        case NmeaSentence::Hdt: {
            if (!r.variation_deg) return {};
            const double true_heading = r.magnetic_heading_deg + *r.variation_deg;
            return fmt::format("{}HDT,{:.1f},T", talker, heading_to_tenth(true_heading));
        }
        case NmeaSentence::Rot:
            if (!std::isfinite(r.rate_of_turn_deg_per_s)) return {};
            return fmt::format("{}ROT,{},A", talker, tenths(r.rate_of_turn_deg_per_s * 60.0));
        case NmeaSentence::Xdr:
            if (!std::isfinite(r.pitch_deg) || !std::isfinite(r.roll_deg)) return {};
            // The names OpenCPN's dashboard and gpsd 3.25 read; roll positive to starboard.
            return fmt::format("{}XDR,A,{},D,PTCH,A,{},D,ROLL", talker, tenths(r.pitch_deg), tenths(r.roll_deg));
    }
    return {};
}

}  // namespace

std::string_view nmea_sentence_name(NmeaSentence sentence) {
    for (const auto& [value, name] : kNames)
        if (value == sentence) return name;
    return "?";
}

std::optional<NmeaSentence> parse_nmea_sentence(std::string_view name) {
    if (name.size() != 3) return std::nullopt;
    for (const auto& [value, known] : kNames) {
        bool same = true;
        for (std::size_t i = 0; i < 3; ++i)
            same = same && std::toupper(static_cast<unsigned char>(name[i])) == known[i];
        if (same) return value;
    }
    return std::nullopt;
}

std::string nmea_talker_problem(std::string_view talker) {
    if (talker.size() != 2) return "a talker ID is two characters (like HC, the heading compass)";
    for (const char c : talker)
        if (!std::isupper(static_cast<unsigned char>(c)) && !std::isdigit(static_cast<unsigned char>(c)))
            return "a talker ID is upper-case letters or digits (like HC, the heading compass)";
    return {};
}

unsigned nmea_checksum(std::string_view body) {
    unsigned sum = 0;
    for (const char c : body) sum ^= static_cast<unsigned char>(c);
    return sum;
}

std::string nmea_frame(std::string_view body) {
    std::string sentence = fmt::format("${}*{:02X}\r\n", body, nmea_checksum(body));
    if (sentence.size() > kNmeaMaxSentenceLength)
        throw Error(fmt::format("an NMEA sentence of {} characters is over the limit of {}: {}", sentence.size(),
                                kNmeaMaxSentenceLength, sentence.substr(0, 20)));
    return sentence;
}

std::vector<std::string> nmea_sentences(const NmeaReading& reading, const std::vector<NmeaSentence>& wanted,
                                        std::string_view talker) {
    std::vector<std::string> out;
    if (!std::isfinite(reading.magnetic_heading_deg)) return out;
    out.reserve(wanted.size());
    for (const NmeaSentence sentence : wanted)
        if (const std::string body = body_of(sentence, reading, talker); !body.empty())
            out.push_back(nmea_frame(body));
    return out;
}

}  // namespace magcald
