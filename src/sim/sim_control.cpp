#include "magcald/sim/sim_control.hpp"

#include "magcald/core/compass.hpp"
#include "magcald/core/error.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <numbers>
#include <sstream>

namespace magcald::sim {
namespace {

std::vector<std::string> words_of(std::string_view line) {
    const auto hash = line.find('#');
    std::istringstream in(std::string(line.substr(0, hash)));
    std::vector<std::string> words;
    for (std::string word; in >> word;) words.push_back(word);
    return words;
}

[[noreturn]] void bad(std::string_view line, const std::string& why) {
    throw ParseError("simulator command \"" + std::string(line) + "\": " + why);
}

double number(std::string_view line, const std::string& word, const char* what) {
    double value = 0;
    const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), value);
    if (ec != std::errc() || end != word.data() + word.size())
        bad(line, std::string(what) + " must be a number, not \"" + word + "\"");
    return value;
}

int error_number(std::string_view line, const std::string& word) {
    static const std::pair<const char*, int> kNames[] = {{"eio", EIO},           {"enxio", ENXIO},
                                                         {"eremoteio", EREMOTEIO}, {"etimedout", ETIMEDOUT},
                                                         {"ebusy", EBUSY},       {"eagain", EAGAIN}};
    for (const auto& [name, value] : kNames)
        if (word == name) return value;
    const double value = number(line, word, "the error (eio, enxio, eremoteio, etimedout, ebusy, eagain or a number)");
    if (value < 1 || value != static_cast<int>(value)) bad(line, "an errno must be a positive integer");
    return static_cast<int>(value);
}

void expect_count(std::string_view line, const std::vector<std::string>& words, std::size_t low, std::size_t high,
                  const char* usage) {
    if (words.size() < low || words.size() > high) bad(line, std::string("usage: ") + usage);
}

bool on_off(std::string_view line, const std::string& word) {
    if (word == "on") return true;
    if (word == "off") return false;
    bad(line, "expected on or off, not \"" + word + "\"");
}

double finite(std::string_view line, const std::string& word, const char* what) {
    const double value = number(line, word, what);
    if (!std::isfinite(value)) bad(line, std::string(what) + " must be a finite number, not \"" + word + "\"");
    return value;
}

std::optional<AccelModel> accel_named(std::string_view line, const std::string& word) {
    if (word == "none") return std::nullopt;
    if (word == "mpu6050" || word == "mpu6500" || word == "mpu9250" || word == "adxl345") return parse_accel_name(word);
    bad(line, "the accelerometer must be mpu6050, mpu6500, mpu9250, adxl345 or none, not \"" + word + "\"");
}

}  // namespace

SimController::SimController(SimTarget& sim) : sim_(sim) { apply_motion(); }

double SimController::turn_at(double seconds) const {
    return turn_deg_ + spin_deg_per_s_ * (seconds - spin_start_s_);
}

void SimController::update_motion() {
    if (end_scenario()) apply_acceleration();  // the scenario had set it too
    apply_motion();
}

void SimController::update_acceleration() {
    if (end_scenario()) apply_motion();
    apply_acceleration();
}

bool SimController::end_scenario() {
    if (!scenario_) return false;
    scenario_.reset();
    sim_.set_field_disturbance(nullptr);
    return true;
}

void SimController::apply_motion() {
    const int axis = axis_, sign = sign_;
    const double turn = turn_deg_, rate = spin_deg_per_s_, start = spin_start_s_;
    const Eigen::Vector3d tilt = tilt_deg_;
    const std::optional<Eigen::Quaterniond> base = base_;
    // The face's pose, or the oriented one turned about the (tilted) vertical the same way.
    const auto pose = [=](double turn_deg) {
        if (!base) return face_orientation(axis, sign, turn_deg, tilt);
        return Eigen::Quaterniond(face_orientation(2, 1, turn_deg, tilt) * *base);
    };
    if (rate == 0.0) {
        sim_.set_orientation(pose(turn));
        return;
    }
    sim_.set_motion([=](double seconds) { return pose(turn + rate * (seconds - start)); });
}

void SimController::apply_acceleration() {
    const Eigen::Vector3d constant = acceleration_g_;
    const double amplitude = shake_g_, start = shake_start_s_;
    if (constant.isZero() && amplitude == 0.0) {
        sim_.set_acceleration(nullptr);
        return;
    }
    sim_.set_acceleration([=](double seconds) {
        const double phase = 2 * std::numbers::pi * kShakeHz * (seconds - start);
        return Eigen::Vector3d(constant + Eigen::Vector3d::UnitX() * (amplitude * std::sin(phase)));
    });
}

void SimController::apply(std::string_view line) {
    const auto words = words_of(line);
    if (words.empty()) return;
    const std::string& command = words[0];
    const double now = sim_.seconds();
    auto hold_pose = [&] {  // freeze the current spin angle before changing the pose
        turn_deg_ = turn_at(now);
        spin_start_s_ = now;
    };

    if (command == "heading") {
        expect_count(line, words, 2, 2, "heading DEG");
        axis_ = 2, sign_ = 1;
        base_.reset();
        turn_deg_ = number(line, words[1], "the heading");
        tilt_deg_.setZero();
        spin_deg_per_s_ = 0;
        update_motion();
    } else if (command == "face") {
        expect_count(line, words, 2, 3, "face AXIS [DEG]");
        const std::string& face = words[1];
        if (face.size() != 2 || (face[0] != '+' && face[0] != '-') || face[1] < 'x' || face[1] > 'z')
            bad(line, "the face must be one of +x -x +y -y +z -z, not \"" + face + "\"");
        axis_ = face[1] - 'x';
        sign_ = face[0] == '+' ? 1 : -1;
        base_.reset();
        turn_deg_ = words.size() == 3 ? number(line, words[2], "the turn") : 0.0;
        spin_deg_per_s_ = 0;
        update_motion();
    } else if (command == "orient") {
        expect_count(line, words, 4, 4, "orient ROLL PITCH YAW");
        const double roll = number(line, words[1], "ROLL"), pitch = number(line, words[2], "PITCH"),
                     yaw = number(line, words[3], "YAW");
        if (!std::isfinite(roll) || !std::isfinite(pitch) || !std::isfinite(yaw))
            bad(line, "the angles must be finite numbers of degrees");
        base_ = euler_orientation(roll, pitch, yaw);
        turn_deg_ = 0;
        tilt_deg_.setZero();
        spin_deg_per_s_ = 0;
        update_motion();
    } else if (command == "tilt") {
        expect_count(line, words, 3, 3, "tilt DX DY");
        hold_pose();
        tilt_deg_ = {number(line, words[1], "DX"), number(line, words[2], "DY"), 0.0};
        update_motion();
    } else if (command == "spin") {
        expect_count(line, words, 2, 2, "spin RATE");
        hold_pose();
        spin_deg_per_s_ = number(line, words[1], "the rate");
        update_motion();
    } else if (command == "fault") {
        expect_count(line, words, 3, 3, "fault ERR N");
        const double count = number(line, words[2], "N");
        if (count < 0 || count != static_cast<int>(count)) bad(line, "N must be a whole number of transactions");
        sim_.fail_next(static_cast<int>(count), error_number(line, words[1]));
    } else if (command == "unplug") {
        expect_count(line, words, 1, 1, "unplug");
        sim_.unplug();
    } else if (command == "replug") {
        expect_count(line, words, 1, 1, "replug");
        sim_.replug();
    } else if (command == "chip") {
        expect_count(line, words, 2, 2, "chip hmc5883l|qmc5883l");
        if (words[1] == "hmc5883l")
            sim_.select_chip(ChipModel::Hmc5883l);
        else if (words[1] == "qmc5883l")
            sim_.select_chip(ChipModel::Qmc5883l);
        else
            bad(line, "the chip must be hmc5883l or qmc5883l, not \"" + words[1] + "\"");
    } else if (command == "stall") {
        expect_count(line, words, 2, 2, "stall on|off");
        sim_.hold_data(on_off(line, words[1]));
    } else if (command == "id") {
        expect_count(line, words, 4, 4, "id XX YY ZZ");
        std::array<std::uint8_t, 3> id{};
        for (int i = 0; i < 3; ++i) {
            const std::string& w = words[static_cast<std::size_t>(i + 1)];
            unsigned value = 0;
            const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), value, 16);
            if (ec != std::errc() || end != w.data() + w.size() || value > 0xff)
                bad(line, "an ID byte must be two hex digits, not \"" + w + "\"");
            id[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(value);
        }
        sim_.set_id(id);
    } else if (command == "saturate") {
        expect_count(line, words, 2, 2, "saturate on|off");
        sim_.set_forced_overflow(on_off(line, words[1]));
    } else if (command == "field") {
        expect_count(line, words, 3, 3, "field UT INCL");
        const WorldField field{number(line, words[1], "the field"), number(line, words[2], "the inclination")};
        if (field.total_ut <= 0) bad(line, "the field must be positive");
        sim_.set_field(field);
    } else if (command == "accel") {
        expect_count(line, words, 2, 2, "accel mpu6050|mpu6500|mpu9250|adxl345|none");
        sim_.select_accel(accel_named(line, words[1]));
    } else if (command == "board") {
        expect_count(line, words, 2, 2, "board gy271|gy87|gy85");
        if (words[1] == "gy271")
            sim_.select_board(std::nullopt, false);
        else if (words[1] == "gy87")
            sim_.select_board(AccelModel::Mpu6050, true);
        else if (words[1] == "gy85")
            sim_.select_board(AccelModel::Adxl345, false);
        else
            bad(line, "the board must be gy271, gy87 or gy85, not \"" + words[1] + "\"");
    } else if (command == "accelerate") {
        expect_count(line, words, 4, 4, "accelerate AX AY AZ");
        const Eigen::Vector3d acceleration(finite(line, words[1], "AX"), finite(line, words[2], "AY"),
                                           finite(line, words[3], "AZ"));
        acceleration_g_ = acceleration;
        update_acceleration();
    } else if (command == "accel-mount") {
        expect_count(line, words, 4, 4, "accel-mount ROLL PITCH YAW");
        // Read as [Accelerometer] MountRotation= reads them, so that the config's same three
        // numbers undo it.
        sim_.set_accel_mount(mount_rotation_matrix(Eigen::Vector3d(
            finite(line, words[1], "ROLL"), finite(line, words[2], "PITCH"), finite(line, words[3], "YAW"))));
    } else if (command == "shake") {
        expect_count(line, words, 2, 2, "shake G");
        const double amplitude = finite(line, words[1], "the amplitude G");
        if (amplitude < 0) bad(line, "the amplitude must be >= 0 g, not " + words[1]);
        shake_g_ = amplitude;
        shake_start_s_ = now;
        update_acceleration();
    } else if (command == "scenario") {
        expect_count(line, words, 2, 3, "scenario boat|car|walk|boat-disturbed|none [SEED]");
        start_scenario(line, words, now);
    } else if (command == "temperature") {
        expect_count(line, words, 2, 2, "temperature C|warmup");
        set_temperature(line, words[1]);
    } else if (command == "fifo-overflow") {
        expect_count(line, words, 1, 1, "fifo-overflow");
        sim_.force_fifo_overflow();
    } else {
        bad(line, "unknown command \"" + command +
                      "\" (known: heading, face, orient, tilt, spin, fault, unplug, replug, chip, stall, id, saturate, "
                      "field, accel, board, accelerate, accel-mount, shake, scenario, temperature, fifo-overflow)");
    }
}

void SimController::start_scenario(std::string_view line, const std::vector<std::string>& words, double now) {
    if (words[1] == "none") {
        if (words.size() == 3) bad(line, "scenario none takes no seed");
        if (end_scenario()) {
            apply_acceleration();
            apply_motion();
        }
        return;
    }
    const std::optional<ScenarioKind> kind = scenario_named(words[1]);
    if (!kind) bad(line, "the scenario must be boat, car, walk, boat-disturbed or none, not \"" + words[1] + "\"");
    std::uint64_t seed = 1;
    if (words.size() == 3) {
        const std::string& w = words[2];
        const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), seed);
        if (ec != std::errc() || end != w.data() + w.size())
            bad(line, "the seed must be a whole number from 0 to 18446744073709551615, not \"" + w + "\"");
    }
    const MotionScenario scenario(*kind, seed, sim_.model().field().total_ut);
    // The acceleration first: a target without an accelerometer refuses it before anything changed.
    sim_.set_acceleration(scenario.acceleration(now));
    sim_.set_motion(scenario.motion(now));
    sim_.set_field_disturbance(scenario.field_disturbance(now));
    scenario_ = *kind;
}

void SimController::set_temperature(std::string_view line, const std::string& word) {
    if (word == "warmup") {
        sim_.set_temperature(nullptr);
        return;
    }
    const double celsius = finite(line, word, "the temperature C");
    // The MPU6050's operating range (product specification section 6): the figures hold there.
    if (celsius < kMinTemperatureC || celsius > kMaxTemperatureC)
        bad(line, "the temperature must be within -40..85 C (the chip's operating range), not " + word);
    sim_.set_temperature([celsius](double) { return celsius; });
}

}  // namespace magcald::sim
