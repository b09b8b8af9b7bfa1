#include "magcald/core/error.hpp"
#include "magcald/core/nmea.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace magcald {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();

NmeaReading heading_only(double heading_deg) { return {heading_deg, std::nullopt, kUnknown, kUnknown, kUnknown}; }

const std::vector<NmeaSentence> kAll{NmeaSentence::Hdg, NmeaSentence::Hdm, NmeaSentence::Hdt, NmeaSentence::Rot,
                                     NmeaSentence::Xdr};

TEST(NmeaFrame, TheChecksumIsTheXorOfTheBodyAsInAPublishedSentence) {
    // A GGA sentence quoted with its checksum in NMEA tutorials (and accepted by gpsd).
    EXPECT_EQ(nmea_frame("GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,"),
              "$GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,*76\r\n");
    EXPECT_EQ(nmea_checksum(""), 0u);
    EXPECT_EQ(nmea_checksum("A"), 0x41u);
    EXPECT_EQ(nmea_checksum("AA"), 0u);
}

TEST(NmeaFrame, ASentenceOverEightyTwoCharactersIsRefused) {
    const std::string body76(76, 'A');  // "$" + 76 + "*HH" + CR LF = 82
    EXPECT_EQ(nmea_frame(body76).size(), kNmeaMaxSentenceLength);
    EXPECT_THROW(nmea_frame(body76 + "A"), Error);
    // The refusal names the length, the limit and the sentence's first 20 characters.
    try {
        nmea_frame(body76 + "A");
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), ("an NMEA sentence of 83 characters is over the limit of 82: $" + std::string(19, 'A')).c_str());
    }
}

TEST(NmeaSentences, HdgCarriesTheDeclinationAsVariationEastOrWest) {
    NmeaReading r = heading_only(98.3);
    r.variation_deg = -1.54;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Hdg}, "HC"), ElementsAre("$HCHDG,98.3,,,1.5,W*0D\r\n"));
    r.variation_deg = 2.5;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Hdg}, "II"), ElementsAre(nmea_frame("IIHDG,98.3,,,2.5,E")));
    r.variation_deg = 0.0;  // none, and known: east by convention
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Hdg}, "HC"), ElementsAre(nmea_frame("HCHDG,98.3,,,0.0,E")));
    r.variation_deg.reset();  // not known: the variation fields are empty, as the standard allows
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Hdg}, "HC"), ElementsAre(nmea_frame("HCHDG,98.3,,,,")));
}

TEST(NmeaSentences, HdtIsTheMagneticHeadingPlusTheVariationAndOnlyWhenItIsKnown) {
    NmeaReading r = heading_only(350.0);
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Hdt}, "HC"), IsEmpty());
    r.variation_deg = 12.34;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Hdt}, "HC"), ElementsAre(nmea_frame("HCHDT,2.3,T")));
    r.magnetic_heading_deg = 10.0;
    r.variation_deg = -15.0;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Hdt}, "HC"), ElementsAre(nmea_frame("HCHDT,355.0,T")));
}

TEST(NmeaSentences, AHeadingThatRoundsUpTo360IsZero) {
    EXPECT_THAT(nmea_sentences(heading_only(359.96), {NmeaSentence::Hdm}, "HC"), ElementsAre(nmea_frame("HCHDM,0.0,M")));
    EXPECT_THAT(nmea_sentences(heading_only(359.94), {NmeaSentence::Hdm}, "HC"),
                ElementsAre(nmea_frame("HCHDM,359.9,M")));
    NmeaReading r = heading_only(359.0);
    r.variation_deg = 0.97;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Hdt}, "HC"), ElementsAre("$HCHDT,0.0,T*29\r\n"));
}

TEST(NmeaSentences, RotIsDegreesAMinuteNegativeToPort) {
    NmeaReading r = heading_only(90.0);
    r.rate_of_turn_deg_per_s = -1.5;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Rot}, "HC"), ElementsAre(nmea_frame("HCROT,-90.0,A")));
    r.rate_of_turn_deg_per_s = 0.2;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Rot}, "HC"), ElementsAre(nmea_frame("HCROT,12.0,A")));
    r.rate_of_turn_deg_per_s = -0.0001;  // rounds to zero: no "-0.0"
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Rot}, "HC"), ElementsAre(nmea_frame("HCROT,0.0,A")));
}

TEST(NmeaSentences, XdrNamesPitchAndRollAsOpenCpnReadsThem) {
    NmeaReading r = heading_only(90.0);
    r.pitch_deg = 3.26;
    r.roll_deg = -12.0;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Xdr}, "HC"),
                ElementsAre(nmea_frame("HCXDR,A,3.3,D,PTCH,A,-12.0,D,ROLL")));
    r.roll_deg = kUnknown;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Xdr}, "HC"), IsEmpty());
}

TEST(NmeaSentences, OnlyTheSentencesWhoseDataIsThereGoOutInTheOrderAsked) {
    NmeaReading r = heading_only(45.04);
    EXPECT_THAT(nmea_sentences(r, kAll, "HC"), ElementsAre(nmea_frame("HCHDG,45.0,,,,"), nmea_frame("HCHDM,45.0,M")));
    r.variation_deg = 1.0;
    r.rate_of_turn_deg_per_s = 1.0;
    r.pitch_deg = r.roll_deg = 0.0;
    EXPECT_THAT(nmea_sentences(r, {NmeaSentence::Xdr, NmeaSentence::Hdt}, "HC"),
                ElementsAre(nmea_frame("HCXDR,A,0.0,D,PTCH,A,0.0,D,ROLL"), nmea_frame("HCHDT,46.0,T")));
    for (const std::string& sentence : nmea_sentences(r, kAll, "HC")) EXPECT_LE(sentence.size(), kNmeaMaxSentenceLength);
}

TEST(NmeaSentences, NoValidHeadingSendsNothingAtAll) {
    NmeaReading r = heading_only(kUnknown);
    r.variation_deg = 1.0;
    r.rate_of_turn_deg_per_s = 1.0;
    r.pitch_deg = r.roll_deg = 1.0;
    EXPECT_THAT(nmea_sentences(r, kAll, "HC"), IsEmpty());
    EXPECT_THAT(nmea_sentences(heading_only(std::numeric_limits<double>::infinity()), kAll, "HC"), IsEmpty());
}

TEST(NmeaNames, SentenceNamesAndTalkerIds) {
    EXPECT_EQ(parse_nmea_sentence("hdt"), NmeaSentence::Hdt);
    EXPECT_EQ(parse_nmea_sentence("XDR"), NmeaSentence::Xdr);
    EXPECT_EQ(parse_nmea_sentence("GGA"), std::nullopt);
    EXPECT_EQ(parse_nmea_sentence("HDTX"), std::nullopt);
    EXPECT_EQ(parse_nmea_sentence("MDT"), std::nullopt) << "every letter counts, the first too";
    EXPECT_EQ(parse_nmea_sentence("HDx"), std::nullopt);
    for (const NmeaSentence s : kAll) EXPECT_EQ(parse_nmea_sentence(nmea_sentence_name(s)), s);
    EXPECT_EQ(nmea_talker_problem("HC"), "");
    EXPECT_EQ(nmea_talker_problem("P1"), "");
    EXPECT_THAT(nmea_talker_problem("hc"), ::testing::HasSubstr("upper-case"));
    EXPECT_THAT(nmea_talker_problem("HCX"), ::testing::HasSubstr("two characters"));
    EXPECT_THAT(nmea_talker_problem("H,"), ::testing::HasSubstr("upper-case"));
}

}  // namespace
}  // namespace magcald
