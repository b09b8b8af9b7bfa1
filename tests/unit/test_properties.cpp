// The D-Bus property table: one row per property; signatures, documentation and change
// detection come from it. (The live vtable and the XML are checked over a real bus in
// tests/integration/test_dbus_api.cpp.)
#include "magcald/service/properties.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

namespace magcald::service {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> changes(const PublishedState& before, const PublishedState& after) {
    std::vector<const Property*> changed;
    changed_properties(before, after, changed);
    std::vector<std::string> names;
    for (const Property* p : changed) names.emplace_back(p->name);
    return names;
}

TEST(Properties, EveryRowHasAUniqueNameADocAndASignatureFromItsType) {
    std::set<std::string> names;
    const PublishedState state;
    for (const Property& p : properties()) {
        EXPECT_TRUE(names.insert(p.name).second) << p.name << " twice";
        EXPECT_GT(std::string(p.doc).size(), 10u) << p.name;
        EXPECT_EQ(find_property(p.name), &p);
    }
    EXPECT_EQ(names.size(), 41u);
    EXPECT_STREQ(dbus_signature(find_property("Attitude")->value(state)), "(dddd)");
    EXPECT_STREQ(dbus_signature(find_property("RateOfTurn")->value(state)), "d");
    EXPECT_STREQ(dbus_signature(find_property("FilterState")->value(state)), "s");
    EXPECT_STREQ(dbus_signature(find_property("FifoOverflows")->value(state)), "t");
    EXPECT_STREQ(dbus_signature(find_property("Pitch")->value(state)), "d");
    EXPECT_STREQ(dbus_signature(find_property("Gravity")->value(state)), "(ddd)");
    EXPECT_STREQ(dbus_signature(find_property("TiltCompensated")->value(state)), "b");
    EXPECT_STREQ(dbus_signature(find_property("TiltState")->value(state)), "s");
    EXPECT_STREQ(dbus_signature(find_property("AccelerometerAddress")->value(state)), "q");
    EXPECT_STREQ(dbus_signature(find_property("Heading")->value(state)), "d");
    EXPECT_STREQ(dbus_signature(find_property("Field")->value(state)), "(ddd)");
    EXPECT_STREQ(dbus_signature(find_property("RawField")->value(state)), "(nnn)");
    EXPECT_STREQ(dbus_signature(find_property("TimestampUSec")->value(state)), "t");
    EXPECT_STREQ(dbus_signature(find_property("State")->value(state)), "s");
    EXPECT_STREQ(dbus_signature(find_property("Calibrated")->value(state)), "b");
    EXPECT_STREQ(dbus_signature(find_property("Address")->value(state)), "q");
    EXPECT_STREQ(dbus_signature(find_property("CalibrationPath")->value(state)), "s");
    EXPECT_EQ(find_property("Nope"), nullptr);
}

TEST(Properties, ValuesComeFromTheStateAndEnumsShowTheirNames) {
    PublishedState s;
    s.state = SensorState::NoDevice;
    s.calibration_method = CalibrationMethod::SixFace;
    s.device = "/dev/i2c-3";
    s.address = 0x1E;
    EXPECT_STREQ(std::get<Text>(find_property("State")->value(s)).value, "no-device");
    EXPECT_STREQ(std::get<Text>(find_property("CalibrationMethod")->value(s)).value, "six-face");
    EXPECT_STREQ(std::get<Text>(find_property("Chip")->value(s)).value, "") << "no chip found yet";
    s.chip = ChipModel::Hmc5883l;
    EXPECT_STREQ(std::get<Text>(find_property("Chip")->value(s)).value, "HMC5883L");
    EXPECT_STREQ(std::get<Text>(find_property("Device")->value(s)).value, "/dev/i2c-3");
    s.calibration_path = "/var/lib/magcald/calibration.conf";
    EXPECT_STREQ(std::get<Text>(find_property("CalibrationPath")->value(s)).value, "/var/lib/magcald/calibration.conf");
    EXPECT_EQ(std::get<std::uint16_t>(find_property("Address")->value(s)), 0x1E);
    s.state = SensorState::Disturbed;
    s.declination_source = DeclinationSource::Fallback;
    EXPECT_STREQ(std::get<Text>(find_property("State")->value(s)).value, "disturbed");
    EXPECT_STREQ(std::get<Text>(find_property("DeclinationSource")->value(s)).value, "fallback");
}

TEST(Properties, TheFilterRowsReadTheirMembersAndAnnounceAChange) {
    PublishedState s;
    EXPECT_STREQ(std::get<Text>(find_property("FilterState")->value(s)).value, "none") << "no gyroscope yet";
    EXPECT_TRUE(std::isnan(std::get<Quaternion4>(find_property("Attitude")->value(s)).w));
    PublishedState after = s;
    after.attitude = {0.5, -0.5, 0.25, 0.75};
    after.rate_of_turn_dps = -3.5;
    after.filter_state = "accelerating";
    const Quaternion4 q = std::get<Quaternion4>(find_property("Attitude")->value(after));
    EXPECT_EQ(q.w, 0.5);
    EXPECT_EQ(q.x, -0.5);
    EXPECT_EQ(q.y, 0.25);
    EXPECT_EQ(q.z, 0.75);
    EXPECT_EQ(std::get<double>(find_property("RateOfTurn")->value(after)), -3.5);
    EXPECT_THAT(changes(s, after), ElementsAre("Attitude", "RateOfTurn", "FilterState"));
    PublishedState only_z = after;
    only_z.attitude[3] = 0.7;
    EXPECT_THAT(changes(after, only_z), ElementsAre("Attitude")) << "every element of the quaternion is compared";
}

TEST(Properties, TheLocationRowsReadTheirMembers) {
    PublishedState s;
    for (const char* name : {"ExpectedFieldStrength", "ExpectedInclination", "Inclination", "Disturbance"})
        EXPECT_TRUE(std::isnan(std::get<double>(find_property(name)->value(s)))) << name << " is NaN until known";
    EXPECT_TRUE(std::isnan(std::get<Vector3>(find_property("Location")->value(s)).x));
    s.expected_field_ut = 49.5;
    s.expected_inclination_deg = 67.1;
    s.sample.inclination_deg = 66.0;
    s.disturbance_percent = -3.5;
    s.location = Eigen::Vector3d(52, 4, 0.1);
    s.location_detail = "WMM-2025";
    EXPECT_EQ(std::get<double>(find_property("ExpectedFieldStrength")->value(s)), 49.5);
    EXPECT_EQ(std::get<double>(find_property("ExpectedInclination")->value(s)), 67.1);
    EXPECT_EQ(std::get<double>(find_property("Inclination")->value(s)), 66.0);
    EXPECT_EQ(std::get<double>(find_property("Disturbance")->value(s)), -3.5);
    EXPECT_EQ(std::get<Vector3>(find_property("Location")->value(s)).z, 0.1);
    EXPECT_STREQ(std::get<Text>(find_property("LocationDetail")->value(s)).value, "WMM-2025");
    for (const char* name : {"ExpectedFieldStrength", "Inclination", "Disturbance", "DeclinationSource"})
        EXPECT_EQ(find_property(name)->change, Change::Announced) << name;
}

TEST(Properties, OnlyChangedAnnouncedValuesAreReportedInTableOrder) {
    PublishedState before;
    EXPECT_THAT(changes(before, before), IsEmpty()) << "NaN (no sample) equals NaN";
    PublishedState after = before;
    after.sample.heading_deg = 12.5;
    after.sample.raw.counts = {1, 2, 3};
    after.state = SensorState::Running;
    EXPECT_THAT(changes(before, after), ElementsAre("Heading", "RawField", "State"));

    PublishedState field = after;
    field.sample.field_ut.y() = 3.0;  // one component of three
    EXPECT_THAT(changes(after, field), ElementsAre("Field"));

    PublishedState detail = after;
    detail.state_detail = "gone";
    EXPECT_THAT(changes(after, detail), ElementsAre("StateDetail"));

    PublishedState constant = after;
    constant.device = "/dev/i2c-9";  // Device is constant: never announced
    EXPECT_THAT(changes(after, constant), IsEmpty());
    PublishedState swapped = after;  // a board swap: Chip and Address are announced
    swapped.chip = ChipModel::Qmc5883l;
    swapped.address = 0x0D;
    EXPECT_THAT(changes(after, swapped), ElementsAre("Chip", "Address"));

    PublishedState back = after;
    back.sample.heading_deg = kNaN;
    EXPECT_THAT(changes(after, back), ElementsAre("Heading")) << "a value becoming NaN is a change";
}

TEST(Properties, SameValueComparesByTypeAndValue) {
    EXPECT_TRUE(same_value(PropertyValue{kNaN}, PropertyValue{kNaN}));
    EXPECT_FALSE(same_value(PropertyValue{1.0}, PropertyValue{kNaN}));
    EXPECT_FALSE(same_value(PropertyValue{1.0}, PropertyValue{true}));
    EXPECT_TRUE(same_value(PropertyValue{Text{"a"}}, PropertyValue{Text{std::string("a").c_str()}}));
    EXPECT_FALSE(same_value(PropertyValue{Counts3{1, 2, 3}}, PropertyValue{Counts3{1, 2, 4}}));
    EXPECT_TRUE(same_value(PropertyValue{Vector3{kNaN, 1, 2}}, PropertyValue{Vector3{kNaN, 1, 2}}));
}

}  // namespace
}  // namespace magcald::service
