// What the D-Bus methods take from a caller (service/dbus_arguments): ReadRaw's bounds, and
// SetCalibration's arguments read from a real sd-bus message.
#include "magcald/service/dbus_arguments.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <memory>

namespace magcald::service {
namespace {

using ::testing::HasSubstr;

TEST(ReadRawBounds, CountsOutsideOneToAThousandAreRefusedNamingTheRange) {
    EXPECT_THAT(read_raw_count_refusal(0, 15).value_or(""), HasSubstr("count must be 1..1000, got 0"));
    EXPECT_THAT(read_raw_count_refusal(1001, 75).value_or(""), HasSubstr("got 1001"));
    EXPECT_EQ(read_raw_count_refusal(1, 15), std::nullopt);
    EXPECT_EQ(read_raw_count_refusal(1000, 75), std::nullopt);
}

TEST(ReadRawBounds, AReadLongerThanSixtySecondsAtTheRateIsRefused) {
    EXPECT_EQ(read_raw_count_refusal(900, 15), std::nullopt) << "exactly 60 s";
    EXPECT_THAT(read_raw_count_refusal(901, 15).value_or(""), HasSubstr("takes 60 s at SampleRate 15 Hz"));
    EXPECT_THAT(read_raw_count_refusal(7, 0.1).value_or(""), HasSubstr("takes 70 s at SampleRate 0.1 Hz"));
    EXPECT_EQ(read_raw_count_refusal(6, 0.1), std::nullopt);
}

TEST(ReadRawBounds, TheTimeoutIsTwiceTheExpectedTimePlusTwoSeconds) {
    EXPECT_EQ(read_raw_timeout_usec(15, 15), 4'000'000u);
    EXPECT_EQ(read_raw_timeout_usec(900, 15), 122'000'000u);
}

// A message built on a started client bus (never sent), read back as the daemon reads it.
class SetCalibrationMessage : public ::testing::Test {
protected:
    void SetUp() override {
        ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds_), 0);
        ASSERT_GE(sd_bus_new(&bus_), 0);
        ASSERT_GE(sd_bus_set_fd(bus_, fds_[0], fds_[0]), 0);
        ASSERT_GE(sd_bus_start(bus_), 0);
        ASSERT_GE(sd_bus_message_new_method_call(bus_, &m_, "org.magcald.Magnetometer1", "/org/magcald/Magnetometer1",
                                                 "org.magcald.Magnetometer1", "SetCalibration"),
                  0);
        const double matrix[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        const double offset[3] = {1.5, -2, 3};
        ASSERT_GE(sd_bus_message_append_array(m_, 'd', matrix, sizeof matrix), 0);
        ASSERT_GE(sd_bus_message_append_array(m_, 'd', offset, sizeof offset), 0);
        ASSERT_GE(sd_bus_message_append(m_, "s", "six-face"), 0);
        ASSERT_GE(sd_bus_message_open_container(m_, 'a', "{sv}"), 0);
    }
    void TearDown() override {
        sd_bus_error_free(&error_);
        sd_bus_message_unref(m_);
        sd_bus_close_unref(bus_);  // never flushed: nothing was sent, and nobody reads the other end
        close(fds_[1]);
    }
    int read_back() {
        if (sd_bus_message_close_container(m_) < 0 || sd_bus_message_seal(m_, 1, 0) < 0 ||
            sd_bus_message_rewind(m_, 1) < 0)
            return -1000;
        return read_set_calibration_arguments(m_, args_, &error_);
    }

    int fds_[2] = {-1, -1};
    sd_bus* bus_ = nullptr;
    sd_bus_message* m_ = nullptr;
    SetCalibrationArguments args_;
    sd_bus_error error_ = SD_BUS_ERROR_NULL;
};

TEST_F(SetCalibrationMessage, DetailsOfEveryTakenTypeBecomeTheFilesText) {
    ASSERT_GE(sd_bus_message_append(m_, "{sv}", "NoiseUT", "d", 0.186), 0);
    ASSERT_GE(sd_bus_message_append(m_, "{sv}", "Date", "s", "2026-12-14T08:00:00Z"), 0);
    ASSERT_GE(sd_bus_message_append(m_, "{sv}", "Samples", "u", 1697u), 0);
    ASSERT_GE(sd_bus_message_append(m_, "{sv}", "RejectedSamples", "i", -3), 0);
    const double angles[3] = {90.5, 89.5, 90};
    ASSERT_GE(sd_bus_message_open_container(m_, 'e', "sv"), 0);
    ASSERT_GE(sd_bus_message_append(m_, "s", "AxisAnglesDeg"), 0);
    ASSERT_GE(sd_bus_message_open_container(m_, 'v', "ad"), 0);
    ASSERT_GE(sd_bus_message_append_array(m_, 'd', angles, sizeof angles), 0);
    ASSERT_GE(sd_bus_message_close_container(m_), 0);
    ASSERT_GE(sd_bus_message_close_container(m_), 0);
    ASSERT_GE(read_back(), 0);
    EXPECT_EQ(args_.matrix, (std::vector<double>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
    EXPECT_EQ(args_.offset_ut, (std::vector<double>{1.5, -2, 3}));
    EXPECT_EQ(args_.method, "six-face");
    ASSERT_EQ(args_.keys.size(), 5u);
    EXPECT_EQ(args_.keys[0].value, "0.186");
    EXPECT_EQ(args_.keys[1].value, "2026-12-14T08:00:00Z");
    EXPECT_EQ(args_.keys[2].value, "1697");
    EXPECT_EQ(args_.keys[3].value, "-3");
    EXPECT_EQ(args_.keys[4].value, "90.5 89.5 90");
}

TEST_F(SetCalibrationMessage, ADetailOfAnotherTypeIsInvalidArgsNamingKeyAndType) {
    ASSERT_GE(sd_bus_message_append(m_, "{sv}", "Samples", "x", INT64_C(5)), 0);
    EXPECT_LT(read_back(), 0);
    EXPECT_TRUE(sd_bus_error_has_name(&error_, SD_BUS_ERROR_INVALID_ARGS));
    EXPECT_THAT(error_.message, HasSubstr("key 'Samples': a value of type 'x' is not taken"));
}

TEST_F(SetCalibrationMessage, MoreDetailsThanTheFileHasAreRefused) {
    for (std::size_t i = 0; i <= kMaxCalibrationKeys; ++i)
        ASSERT_GE(sd_bus_message_append(m_, "{sv}", "NoiseUT", "d", 0.1), 0);
    EXPECT_LT(read_back(), 0);
    EXPECT_THAT(error_.message, HasSubstr("more than 32 keys"));
}

}  // namespace
}  // namespace magcald::service
