// The name tables: one spelling per method, chip and state, text only at the edges.
#include "magcald/core/calibration.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/service/published_state.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace magcald {
namespace {

TEST(Names, MethodNamesRoundTripAndTheFitMethodsExcludeIdentity) {
    for (CalibrationMethod m : {CalibrationMethod::Identity, CalibrationMethod::Seed, CalibrationMethod::SixFace})
        EXPECT_EQ(parse_method(method_name(m)), m);
    EXPECT_EQ(method_name(CalibrationMethod::SixFace), "six-face");
    EXPECT_EQ(parse_method("Six-Face"), std::nullopt) << "method names are exact";
    EXPECT_EQ(parse_method("sixface"), std::nullopt);
    EXPECT_EQ(method_names(fit_methods()), "seed, six-face, ellipsoid, hybrid, gravity");
}

TEST(Names, ChipNamesAreCaseInsensitiveOnInput) {
    EXPECT_EQ(chip_name(ChipModel::Hmc5883l), "HMC5883L");
    EXPECT_EQ(parse_chip_name("hmc5883l"), ChipModel::Hmc5883l);
    EXPECT_EQ(parse_chip_name("HMC5883"), std::nullopt);
    EXPECT_EQ(chip_name(ChipModel::Qmc5883l), "QMC5883L");
    EXPECT_EQ(parse_chip_name("QMC5883l"), ChipModel::Qmc5883l);
    EXPECT_EQ(known_chip_names(), "HMC5883L, QMC5883L");
}

TEST(Names, EveryStateHasItsOwnName) {
    using service::SensorState;
    std::set<std::string> names;
    for (SensorState s : {SensorState::Starting, SensorState::Running, SensorState::Disturbed, SensorState::NoDevice,
                          SensorState::DeviceError, SensorState::Saturated})
        names.insert(std::string(service::state_name(s)));
    EXPECT_EQ(names, (std::set<std::string>{"starting", "running", "disturbed", "no-device", "device-error",
                                            "saturated"}));
}

TEST(Names, EveryDeclinationSourceHasItsOwnName) {
    using service::DeclinationSource;
    std::set<std::string> names;
    for (DeclinationSource s : {DeclinationSource::Config, DeclinationSource::Model, DeclinationSource::Fallback})
        names.insert(std::string(service::declination_source_name(s)));
    EXPECT_EQ(names, (std::set<std::string>{"config", "model", "fallback"}));
}

}  // namespace
}  // namespace magcald
