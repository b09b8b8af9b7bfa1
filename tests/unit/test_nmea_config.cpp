// The config's [Nmea] section.
#include "magcald/service/config.hpp"
#include "test_errors_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace magcald::service {
namespace {

using test::config_error_of;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(NmeaConfig, OffByDefaultWithTheDocumentedDefaults) {
    const DaemonConfig c = parse_config("", "test.conf");
    EXPECT_FALSE(c.nmea.enabled());
    EXPECT_THAT(c.nmea.sentences,
                ElementsAre(NmeaSentence::Hdg, NmeaSentence::Hdt, NmeaSentence::Rot, NmeaSentence::Xdr));
    EXPECT_EQ(c.nmea.talker, "HC");
    EXPECT_EQ(c.nmea.rate_hz, 10.0);
    EXPECT_EQ(c.nmea.max_clients, 8);
    EXPECT_FALSE(c.declination_given) << "no Declination= line: the true heading is not known";
}

TEST(NmeaConfig, EveryKeyIsRead) {
    const DaemonConfig c = parse_config(
        "[Nmea]\nSentences=hdt, HDM XDR\nTalker=II\nRate=2.5\nUdp=192.168.1.255:2000\nTcp=0.0.0.0:10111\n"
        "MaxClients=3\n[Compass]\nDeclination=1.5\n",
        "test.conf");
    EXPECT_TRUE(c.nmea.enabled());
    EXPECT_THAT(c.nmea.sentences, ElementsAre(NmeaSentence::Hdt, NmeaSentence::Hdm, NmeaSentence::Xdr));
    EXPECT_EQ(c.nmea.talker, "II");
    EXPECT_EQ(c.nmea.rate_hz, 2.5);
    EXPECT_EQ(c.nmea.udp, (IpEndpoint{"192.168.1.255", 2000}));
    EXPECT_EQ(c.nmea.tcp, (IpEndpoint{"0.0.0.0", 10111}));
    EXPECT_EQ(c.nmea.max_clients, 3);
    EXPECT_TRUE(c.declination_given);
}

TEST(NmeaConfig, TcpListensOnLocalhostUnlessAnAddressIsGiven) {
    EXPECT_EQ(parse_config("[Nmea]\nTcp=10110\n", "t").nmea.tcp, (IpEndpoint{"127.0.0.1", 10110}));
    EXPECT_EQ(parse_config("[Nmea]\nTcp=[::1]:2001\n", "t").nmea.tcp, (IpEndpoint{"::1", 2001}));
    EXPECT_EQ(parse_config("[Nmea]\nTcp=127.0.0.1:0\n", "t").nmea.tcp, (IpEndpoint{"127.0.0.1", 0}))
        << "the kernel picks the port";
    EXPECT_EQ(parse_config("[Nmea]\nUdp=10.0.0.7\n", "t").nmea.udp, (IpEndpoint{"10.0.0.7", kNmeaPort}));
    EXPECT_EQ(parse_config("[Nmea]\nUdp=::1\n", "t").nmea.udp, (IpEndpoint{"::1", kNmeaPort}));
}

TEST(NmeaConfig, BadValuesNameTheLineAndWhy) {
    EXPECT_EQ(config_error_of("[Nmea]\nUdp=127.0.0.1:1\nSentences=HDT,GGA\n"),
              "test.conf:3: [Nmea] Sentences=HDT,GGA: unknown sentence GGA (supported: HDG HDM HDT ROT XDR)");
    EXPECT_THAT(config_error_of("[Nmea]\nSentences=HDT hdt\n"), HasSubstr("HDT is named twice"));
    EXPECT_THAT(config_error_of("[Nmea]\nSentences= , \n"), HasSubstr("needs at least one"));
    EXPECT_THAT(config_error_of("[Nmea]\nTalker=hc\n"), HasSubstr("Talker=hc: a talker ID is upper-case"));
    EXPECT_THAT(config_error_of("[Nmea]\nRate=100\n"), HasSubstr("Rate=100: must be in [0.1, 50]"));
    EXPECT_THAT(config_error_of("[Nmea]\nUdp=boat.local:10110\n"), HasSubstr("not a numeric IPv4 or IPv6 address"));
    EXPECT_THAT(config_error_of("[Nmea]\nUdp=127.0.0.1:70000\n"), HasSubstr("the port must be in [1, 65535]"));
    EXPECT_THAT(config_error_of("[Nmea]\nUdp=127.0.0.1:0\n"), HasSubstr("the port must be in [1, 65535]"));
    EXPECT_THAT(config_error_of("[Nmea]\nTcp=127.0.0.1:65536\n"), HasSubstr("the port must be in [0, 65535]"));
    EXPECT_THAT(config_error_of("[Nmea]\nUdp=10110\n"), HasSubstr("not a numeric"))
        << "a bare port is a TCP listening shorthand only: a datagram needs an address";
    EXPECT_THAT(config_error_of("[Nmea]\nTcp=[::1\n"), HasSubstr("needs its ]"));
    EXPECT_THAT(config_error_of("[Nmea]\nTcp=:10110\n"), HasSubstr("needs an address"));
    EXPECT_THAT(config_error_of("[Nmea]\nMaxClients=0\n"), HasSubstr("must be in [1, 64]"));
    EXPECT_THAT(config_error_of("[Nmea]\nTcp=10110\nMaxClients=65\n"), HasSubstr("must be in [1, 64]"));
    // Both ends of the range are taken: one client (a single chart plotter), or 64.
    EXPECT_EQ(parse_config("[Nmea]\nTcp=10110\nMaxClients=1\n", "t").nmea.max_clients, 1);
    EXPECT_EQ(parse_config("[Nmea]\nTcp=10110\nMaxClients=64\n", "t").nmea.max_clients, 64);
    EXPECT_THAT(config_error_of("[Nmea]\nPort=1\n"), HasSubstr("unknown key in [Nmea]"));
}

TEST(NmeaConfig, SettingsWithoutAnOutputAreAnErrorNotASilentNoOp) {
    EXPECT_EQ(config_error_of("[Nmea]\nTalker=II\n"),
              "test.conf:2: [Nmea] Talker=II: the NMEA output needs Udp= or Tcp= (where to send)");
}

}  // namespace
}  // namespace magcald::service
