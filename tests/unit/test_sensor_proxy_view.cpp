// The iio-sensor-proxy compass interface's pure parts: what HasCompass and CompassHeading show
// for each daemon state, and the words when the bus name cannot be ours. The bus side (claims,
// signals, a real owner, the policy) is in tests/integration/test_dbus_sensor_proxy.cpp.
#include "magcald/service/sensor_proxy.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <limits>
#include <string>

namespace magcald::service {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

PublishedState proxy_state_with_heading(SensorState state, double heading_deg, bool valid = true) {
    PublishedState published;
    published.state = state;
    published.sample.valid = valid;
    published.sample.heading_deg = heading_deg;
    return published;
}

// A compass is there while a magnetometer answers (running, disturbed, saturated); the heading
// only with a valid sample's heading in [0, 360), else -1, as iio-sensor-proxy shows no heading.
TEST(CompassView, AChipThatAnswersIsACompassAndOnlyAValidHeadingInRangeIsShown) {
    for (const SensorState answering : {SensorState::Running, SensorState::Disturbed, SensorState::Saturated}) {
        EXPECT_EQ(compass_view(proxy_state_with_heading(answering, 123.5)), (CompassView{true, 123.5}));
        EXPECT_EQ(compass_view(proxy_state_with_heading(answering, 123.5, false)), (CompassView{true, -1.0})) << "no valid sample";
    }
    for (const SensorState silent : {SensorState::Starting, SensorState::NoDevice, SensorState::DeviceError})
        EXPECT_EQ(compass_view(proxy_state_with_heading(silent, 123.5)), (CompassView{false, -1.0}));
    EXPECT_EQ(compass_view(proxy_state_with_heading(SensorState::Running, 0.0)), (CompassView{true, 0.0})) << "north is a heading";
    EXPECT_EQ(compass_view(proxy_state_with_heading(SensorState::Running, 359.99)), (CompassView{true, 359.99}));
    for (const double outside : {-0.01, 360.0, std::nan(""), std::numeric_limits<double>::infinity()})
        EXPECT_EQ(compass_view(proxy_state_with_heading(SensorState::Running, outside)), (CompassView{true, -1.0})) << outside;
}

TEST(SensorProxyNameRefusal, OwnedPolicyAndOtherErrorsEachNameTheRemedy) {
    int owner_asked = 0;
    const auto owner = [&] {
        ++owner_asked;
        return std::string("iio-sensor-proxy (user root, pid 42)");
    };
    const std::string owned = name_refusal_words(-EEXIST, owner, "magcald");
    EXPECT_THAT(owned, HasSubstr("net.hadess.SensorProxy is owned by another program: iio-sensor-proxy (user root, "
                                 "pid 42). magcald serves org.magcald.Magnetometer1 only"));
    EXPECT_THAT(owned, HasSubstr("systemctl disable --now iio-sensor-proxy"));
    EXPECT_EQ(owner_asked, 1);
    for (const int policy : {-EACCES, -EPERM}) {
        const std::string refused = name_refusal_words(policy, owner, "magcald");
        EXPECT_THAT(refused, HasSubstr("the bus policy does not let user magcald own net.hadess.SensorProxy "
                                       "(is magcald-sensorproxy.conf installed"))
            << policy;
        EXPECT_THAT(refused, HasSubstr("org.magcald.Magnetometer1 only"));
    }
    const std::string other = name_refusal_words(-EIO, owner, "magcald");
    EXPECT_THAT(other, HasSubstr("cannot own net.hadess.SensorProxy: Input/output error. magcald serves"));
    EXPECT_THAT(other, Not(HasSubstr("policy")));
    EXPECT_EQ(owner_asked, 1) << "the owner is asked about only when there is one";
}

}  // namespace
}  // namespace magcald::service
