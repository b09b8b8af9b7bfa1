// NMEA 0183 heading sentences, as text: what the daemon's [Nmea] output sends to boats'
// instruments, gpsd, OpenCPN and Signal K (docs/integrations.md). Pure: no sockets here.
//
// A sentence is "$" + talker + type + ",fields" + "*" + two hex digits (the XOR of every
// character between "$" and "*") + CR LF, at most 82 characters with both ends.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace magcald {

inline constexpr std::size_t kNmeaMaxSentenceLength = 82;  // "$" to LF included

enum class NmeaSentence {
    Hdg,  // heading, deviation, variation: the magnetic heading with the declination as variation
    Hdm,  // magnetic heading (deprecated by NMEA; gpsd 3.22 ignores it)
    Hdt,  // true heading: only when the declination is known
    Rot,  // rate of turn, degrees a minute, negative to port: only with a gyroscope
    Xdr,  // transducers: pitch (PTCH) and roll (ROLL), degrees: only with an accelerometer
};

// "HDG" ... "XDR".
std::string_view nmea_sentence_name(NmeaSentence sentence);
// From "HDG" (any case); nullopt for another word.
std::optional<NmeaSentence> parse_nmea_sentence(std::string_view name);

// The two characters of a talker ID: upper-case letters or digits. Returns why not, or "".
std::string nmea_talker_problem(std::string_view talker);

// The checksum of the text between "$" and "*": the XOR of its bytes.
unsigned nmea_checksum(std::string_view body);

// "$" + body + "*HH\r\n". Throws Error when the result would exceed 82 characters.
std::string nmea_frame(std::string_view body);

// What one output tick knows. NaN (or nullopt) where a value is not known: its sentence is
// left out, never sent with empty fields (a listener that takes an empty field as zero would
// steer to north).
struct NmeaReading {
    double magnetic_heading_deg;              // NaN: no valid heading, nothing is sent
    std::optional<double> variation_deg;      // the declination, east positive; nullopt: not known
    double rate_of_turn_deg_per_s;            // + to starboard; NaN without a gyroscope
    double pitch_deg;                         // nose up positive; NaN without an accelerometer
    double roll_deg;                          // right side down (heel to starboard) positive
};

// The sentences of `reading`, in the order asked, each framed; those whose data is missing
// are left out (HDT needs the variation, ROT the rate, XDR pitch and roll).
std::vector<std::string> nmea_sentences(const NmeaReading& reading, const std::vector<NmeaSentence>& wanted,
                                        std::string_view talker);

}  // namespace magcald
