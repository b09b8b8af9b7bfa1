// InvenSense MPU6050 accelerometer, gyroscope, temperature and FIFO driver over the abstract
// I2C device (tilt.md section 2, fusion.md section 1; "RM" is the register map
// RM-MPU-6000A-00 rev 4.2, "PS" the product specification PS-MPU-6000A-00 rev 3.4). The
// MPU6500 and MPU9250 share these registers and are told apart by WHO_AM_I only. Differences
// that matter: on the MPU6500/9250 CONFIG's DLPF_CFG filters only the gyro, and the
// accelerometer has its own filter in ACCEL_CONFIG2 (0x1D, A_DLPF_CFG[2:0], ACCEL_FCHOICE_B
// bit 3), so configure() writes the same code there too (its bandwidths are 218, 218, 99,
// 44.8, 21.2, 10.2, 5.05 Hz for codes 0..6: close to the MPU6050's, whose names the settings
// keep); their GYRO_CONFIG bits 1:0 (FCHOICE_B) must be 0 for DLPF_CFG to apply, which
// gyro_config_byte() leaves them; their FIFO holds 512 bytes, the MPU6050's 1024; and their
// temperature is raw / 333.87 + 21 C, the MPU6050's raw / 340 + 36.53 C (fusion.md section 1).
//
// The gyroscope is optional in the settings (Settings::gyro): without it configure() writes
// the accelerometer's registers only and leaves GYRO_CONFIG and the FIFO as the chip has them.
// With it the gyro and the accelerometer share one low-pass (CONFIG) and one sample rate
// (SMPLRT_DIV), and the FIFO collects 14-byte frames at that rate: accel X Y Z, temperature,
// gyro X Y Z, big-endian, in register order (FIFO_EN = 0xF8).
//
// Layers, as in the magnetometer drivers:
//   - pure functions (static, no bus): settings -> register bytes, a 6-byte data block ->
//     counts / g / saturation, a 14-byte frame -> ImuFrame, a FIFO byte count -> what to read
//     or whether to empty it, the self-test's factory trim from its 5-bit codes;
//   - single transactions: probe() (WHO_AM_I), collect() (ONE block read 0x3B..0x40),
//     collect_frame() (0x3B..0x48), read_temperature_c() (0x41..0x42), and collect_fifo():
//     the count, then ONE read_stream of whole frames at FIFO_R_W; no waiting;
//   - self_test(), the one part that waits, through an injectable Sleeper.
//
// The chip may be the gate to a magnetometer (GY-86/87: enable_mpu_bypass() in
// accelerometer.hpp), so configure() never resets it and never touches INT_PIN_CFG: a
// DEVICE_RESET would close the bypass and hide the magnetometer behind it. With the gyro it
// writes USER_CTRL whole (FIFO_EN and FIFO_RESET only), which keeps I2C_MST_EN at 0: the
// chip's I2C master would take the auxiliary bus away from the bypass.
#pragma once

#include "magcald/chip/imu.hpp"
#include "magcald/core/accel_model.hpp"
#include "magcald/i2c/device.hpp"

#include <Eigen/Core>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>

namespace magcald::chip {

class Mpu6050 {
public:
    static constexpr std::uint8_t kAddressLow = 0x68;   // AD0 low (most boards)
    static constexpr std::uint8_t kAddressHigh = 0x69;  // AD0 high
    static constexpr std::int16_t kSaturatedLow = -32768, kSaturatedHigh = 32767;

    enum class Register : std::uint8_t {
        SelfTestX = 0x0D,  // XA_TEST[4:2] in bits 7:5, XG_TEST in 4:0 (RM 4.1)
        SelfTestY = 0x0E,
        SelfTestZ = 0x0F,
        SelfTestA = 0x10,  // XA_TEST[1:0] bits 5:4, YA_TEST[1:0] 3:2, ZA_TEST[1:0] 1:0
        SampleRateDivider = 0x19,
        Config = 0x1A,  // EXT_SYNC_SET[5:3], DLPF_CFG[2:0]
        GyroConfig = 0x1B,
        AccelConfig = 0x1C,   // XA/YA/ZA_ST b7/6/5, AFS_SEL[4:3]
        AccelConfig2 = 0x1D,  // MPU6500/9250 only: ACCEL_FCHOICE_B b3, A_DLPF_CFG[2:0]
        FifoEnable = 0x23,  // which data the FIFO collects (FifoEnable bits)
        IntPinConfig = 0x37,
        IntStatus = 0x3A,  // FIFO_OFLOW_INT bit 4, DATA_RDY_INT bit 0 (cleared by reading)
        AccelXHigh = 0x3B,  // X Y Z big-endian 0x3B..0x40: one burst is one sampling instant (RM 4.18)
        AccelXLow = 0x3C,
        AccelYHigh = 0x3D,
        AccelYLow = 0x3E,
        AccelZHigh = 0x3F,
        AccelZLow = 0x40,
        TemperatureHigh = 0x41,
        TemperatureLow = 0x42,
        GyroXHigh = 0x43,  // ..0x48
        UserControl = 0x6A,
        PowerManagement1 = 0x6B,
        FifoCountHigh = 0x72,  // big-endian with 0x73; reading the high byte first latches both (RM 4.30)
        FifoCountLow = 0x73,
        FifoReadWrite = 0x74,  // the FIFO's port: every byte read pops one; the pointer stays (RM 4.31)
        WhoAmI = 0x75,
    };
    enum class PowerManagement1 : std::uint8_t {
        ClockGyroXPll = 0x01,  // CLKSEL 1: RM recommends a gyro PLL over the 8 MHz oscillator
        TemperatureDisable = 0x08,
        Cycle = 0x20,
        Sleep = 0x40,  // set at power-on: the chip starts asleep
        DeviceReset = 0x80,
    };
    enum class UserControl : std::uint8_t { FifoReset = 0x04, I2cMasterEnable = 0x20, FifoEnable = 0x40 };
    // FIFO_EN register bits (one bit takes all three accelerometer axes).
    enum class FifoEnable : std::uint8_t { Accel = 0x08, GyroZ = 0x10, GyroY = 0x20, GyroX = 0x40, Temperature = 0x80 };
    enum class IntPinConfig : std::uint8_t { I2cBypassEnable = 0x02 };
    enum class AccelConfig : std::uint8_t { ZSelfTest = 0x20, YSelfTest = 0x40, XSelfTest = 0x80 };
    enum class WhoAmI : std::uint8_t { Mpu6050 = 0x68, Mpu6500 = 0x70, Mpu9250 = 0x71 };

    // AFS_SEL codes.
    enum class Range : std::uint8_t { G2 = 0, G4 = 1, G8 = 2, G16 = 3 };
    // FS_SEL codes: +-250 500 1000 2000 deg/s.
    enum class GyroRange : std::uint8_t { Dps250 = 0, Dps500 = 1, Dps1000 = 2, Dps2000 = 3 };
    // DLPF_CFG codes: the accelerometer's bandwidth 260 184 94 44 21 10 5 Hz (RM 4.3).
    enum class Filter : std::uint8_t { Hz260 = 0, Hz184 = 1, Hz94 = 2, Hz44 = 3, Hz21 = 4, Hz10 = 5, Hz5 = 6 };

    // A compass samples at 15 Hz or so and wants a still, quiet vertical: 21 Hz halves the
    // noise power of 44 Hz (2.3 mg against 3.3 mg, tilt.md section 2) and lets less
    // vibration alias into the samples; its 8.5 ms delay does not matter at that rate.
    static constexpr Filter kDefaultFilter = Filter::Hz21;

    struct Settings {
        Range range = Range::G2;
        Filter filter = kDefaultFilter;
        std::uint8_t sample_rate_divider = 0;  // rate = gyro output rate / (1 + divider)
        // nullopt: the accelerometer alone (GYRO_CONFIG and the FIFO untouched). Set: GYRO_CONFIG
        // gets this range and the FIFO is started, empty, collecting frames at the sample rate.
        std::optional<GyroRange> gyro;
        bool operator==(const Settings&) const = default;
    };

    struct Reading {
        std::array<std::int16_t, 3> raw{};                  // X Y Z as read
        Eigen::Vector3d g = Eigen::Vector3d::Zero();        // raw / lsb_per_g; NaN on a saturated axis
        std::array<bool, 3> saturated{};                    // at -32768 or +32767
        double lsb_per_g = 0;
        bool any_saturated() const { return saturated[0] || saturated[1] || saturated[2]; }
    };

    struct SelfTestAxis {
        int trim_code = 0;       // the 5-bit factory code
        double factory_trim = 0;  // FT, counts at +-8 g (0 when the code is 0: no trim stored)
        double off = 0, on = 0;  // mean counts at +-8 g, self-test off / on
        double response() const { return on - off; }  // STR
        double change() const;  // (STR - FT) / FT; NaN without a trim
    };
    struct SelfTestResult {
        bool passed = false;
        int range_g = 8;                          // the range the counts were taken at
        double tolerance = 0.14;                  // |change| allowed
        std::array<SelfTestAxis, 3> axes{};
        std::string summary;  // one line in words
        std::string details;  // a table, lines ending in newlines
    };

    using Sleeper = std::function<void(std::chrono::microseconds)>;
    static Sleeper real_sleeper();

    // Reads WHO_AM_I only and writes nothing; nullopt for a value that is none of 0x68 (MPU6050),
    // 0x70 (MPU6500), 0x71 (MPU9250). A NACK propagates as i2c::BusError with the address hint.
    static std::optional<Mpu6050> probe(i2c::Device& device, Sleeper sleeper = {});
    // Why probe() said no, in words (reads WHO_AM_I again).
    static std::string probe_error(i2c::Device& device);
    static std::optional<AccelModel> model_for_who_am_i(std::uint8_t who_am_i);
    static std::string describe_who_am_i_mismatch(const std::string& device_description, std::uint8_t who_am_i);

    AccelModel model() const { return model_; }

    // Wakes the chip (PWR_MGMT_1 = CLKSEL 1, nothing else: no reset, no sleep), then CONFIG,
    // SMPLRT_DIV and ACCEL_CONFIG, and on an MPU6500/9250 ACCEL_CONFIG2. Validates before any
    // write.
    void configure(const Settings& settings);
    const Settings& settings() const { return settings_; }
    bool configured() const { return configured_; }

    // ONE block read of 0x3B..0x40. The data registers hold the latest sample; there is no
    // "new data" flag in the same block, so every call returns one.
    Reading collect();
    // Needs the gyro configured. ONE block read of 0x3B..0x48: the latest sample, all of one
    // instant (RM 4.18), bypassing the FIFO.
    ImuFrame collect_frame();
    // Needs the gyro configured. Reads FIFO_COUNT (one 2-byte block read), then the whole frames
    // plan_fifo_read() allows in ONE read_stream at FIFO_R_W, oldest first; an overflow or a
    // count that is not whole frames empties the FIFO (reset_fifo()) and says so in the batch
    // instead. Never waits, never throws for the FIFO's state (a BusError still propagates).
    // INT_STATUS is not read: its FIFO_OFLOW_INT would cost a third transaction, and the count
    // alone tells (see plan_fifo_read).
    FifoBatch collect_fifo();
    // Empties the FIFO and starts it again: FIFO_EN 0, USER_CTRL FIFO_RESET (FIFO off), FIFO_EN
    // 0xF8, USER_CTRL FIFO_EN. Resetting with the FIFO stopped and nothing enabled lets no
    // partial frame in, so the next byte starts a frame. Four writes, no wait (FIFO_RESET clears
    // itself). A caller may call it at the Schedule's first_data to drop the filter's start-up.
    void reset_fifo();
    // ONE block read of TEMP_OUT 0x41..0x42, in degrees C (temperature_c()).
    double read_temperature_c();
    // Empty when SMPLRT_DIV..ACCEL_CONFIG (one block read; ..ACCEL_CONFIG2 on an MPU6500/9250;
    // ..FIFO_EN with the gyro) and PWR_MGMT_1 (with the gyro: USER_CTRL..PWR_MGMT_1) hold what
    // configure() wrote, else the words.
    std::string check_configuration();
    // The mean of kSelfTestSamples with self-test off and on, against the factory trim. MPU6050:
    // RM 4.1 at +-8 g, passes when every axis is within +-14 %. MPU6500/9250 (their self-test
    // application notes): at +-2 g, 1 kHz and the 99 Hz filter, within 50 %..150 % of ST_OTP =
    // 2620 * 1.01^(code - 1), or 225..675 mg where the code is 0. Restores the configuration,
    // also when something throws halfway. Needs configure() first.
    SelfTestResult self_test();
    static constexpr int kSelfTestSamples = 8;
    static constexpr double kSelfTestTolerance = 0.14;
    static constexpr std::chrono::microseconds kSelfTestSettle{100'000};  // > 5 delays of the 5 Hz filter
    static constexpr double kMpu6500SelfTestTolerance = 0.5;
    static constexpr std::uint8_t kMpu6500SelfTestFilter = 0x02;             // A_DLPF_CFG 2: 99 Hz
    static constexpr std::chrono::microseconds kMpu6500SelfTestSpacing{5'000};  // ~ 1 / (2 x 99 Hz)
    static constexpr double kMpu6500NoTrimLowG = 0.225, kMpu6500NoTrimHighG = 0.675;

    void set_sleeper(Sleeper sleeper);
    i2c::Device& device() const { return *device_; }

    // --- pure parts -----------------------------------------------------------------------
    // Each throws magcald::Error naming the allowed values for a value outside its table.
    static int range_g(Range range);
    static double lsb_per_g(Range range);  // 16384 8192 4096 2048
    static Range range_from_g(int g);
    static double filter_hz(Filter filter);
    static double filter_delay_ms(Filter filter);
    // The table's widest bandwidth that is not above `hz` (never more bandwidth than asked);
    // below 5 Hz or not a number: Error listing the table.
    static Filter filter_for_hz(double hz);
    // The rate the divider counts down: 8 kHz with the filter off (DLPF_CFG 0), else 1 kHz (RM 4.2).
    static double gyro_rate_hz(Filter filter);
    // The largest divider whose rate is still >= sample_rate_hz (at most 255: 3.9 Hz at 1 kHz);
    // the accelerometer itself runs at 1 kHz, so above 1000 Hz: Error.
    static std::uint8_t divider_for(double sample_rate_hz, Filter filter);
    static double sample_rate_hz(const Settings& settings);
    static void validate(const Settings& settings);
    static std::uint8_t config_byte(const Settings& settings) { return static_cast<std::uint8_t>(settings.filter); }
    // A_DLPF_CFG with ACCEL_FCHOICE_B clear (the filter on), for an MPU6500/9250.
    static std::uint8_t accel_config2_byte(const Settings& settings) { return config_byte(settings); }
    static bool has_accel_config2(AccelModel model) { return model != AccelModel::Mpu6050; }
    static std::uint8_t accel_config_byte(Range range) {
        return static_cast<std::uint8_t>(static_cast<unsigned>(range) << 3);  // AFS_SEL[4:3], self-test bits clear
    }
    static constexpr std::uint8_t kAwake = static_cast<std::uint8_t>(PowerManagement1::ClockGyroXPll);
    // A block read from 0x3B: X Y Z, most significant byte first.
    static Reading decode(std::span<const std::uint8_t, 6> block, Range range);

    // --- gyroscope, temperature, FIFO (pure) ----------------------------------------------
    static int gyro_range_dps(GyroRange range);
    static double lsb_per_dps(GyroRange range);  // 131 65.5 32.8 16.4 (PS 6.1)
    static GyroRange gyro_range_from_dps(int dps);
    // FS_SEL[4:3]; the self-test bits 7:5 and the MPU6500/9250's FCHOICE_B 1:0 clear.
    static std::uint8_t gyro_config_byte(GyroRange range) {
        return static_cast<std::uint8_t>(static_cast<unsigned>(range) << 3);
    }
    // The gyro's bandwidth for a DLPF_CFG code: MPU6050 256 188 98 42 20 10 5 Hz, MPU6500/9250
    // 250 184 92 41 20 10 5 Hz (fusion.md section 1).
    static double gyro_filter_hz(Filter filter, AccelModel model);
    // The anti-alias default for a sample rate: the widest filter at or below half the rate
    // (100 Hz -> 44 Hz, 200 Hz -> 94 Hz, 50 Hz -> 21 Hz).
    static Filter filter_for_rate(double sample_rate_hz);
    // Counts -> deg/s X Y Z; saturation as decode()'s: NaN on a rail.
    static void decode_gyro(std::span<const std::uint8_t, 6> block, GyroRange range, ImuFrame& frame);
    static double temperature_c(std::int16_t raw, AccelModel model);
    // A frame as the FIFO (or a 0x3B..0x48 burst) holds it: accel X Y Z, temperature, gyro X Y Z.
    static constexpr std::size_t kFrameBytes = 14;
    static ImuFrame decode_frame(std::span<const std::uint8_t, kFrameBytes> frame, Range range, GyroRange gyro,
                                 AccelModel model);
    static constexpr std::uint8_t kFifoEnableFrames = 0xF8;  // TEMP | XG | YG | ZG | ACCEL
    static constexpr std::uint8_t kUserControlFifo = static_cast<std::uint8_t>(UserControl::FifoEnable);
    static constexpr std::uint8_t kUserControlFifoReset = static_cast<std::uint8_t>(UserControl::FifoReset);
    // 1024 bytes (MPU6050), 512 (MPU6500/9250).
    static std::size_t fifo_capacity(AccelModel model);
    // What a FIFO_COUNT means. More than capacity - 14 bytes leaves no room for another frame:
    // an aligned FIFO holds 73 frames (1022 bytes; 36 in 512) and the next sample overwrites the
    // oldest bytes, and a full count (1024, 512: no multiple of 14) says it already has. Either
    // is an overflow. A count that is not whole frames is a stream out of step (the frames no
    // longer start where the reader thinks). Both: empty it, frames_lost = the whole frames
    // thrown away. Else: read min(frames, max_frames), the rest wait.
    struct FifoPlan {
        std::size_t frames_to_read = 0;
        bool overflowed = false;
        bool misaligned = false;
        int frames_lost = 0;
        int frames_waiting = 0;
        bool reset() const { return overflowed || misaligned; }
    };
    static FifoPlan plan_fifo_read(std::uint16_t count, AccelModel model, std::size_t max_frames = kMaxFifoFrames);
    // The 5-bit accelerometer trim codes X Y Z from registers 0x0D..0x10.
    static std::array<int, 3> accel_trim_codes(std::span<const std::uint8_t, 4> self_test_registers);
    // FT = 4096 * 0.34 * (0.92 / 0.34)^((code - 1) / 30), counts at +-8 g; 0 for code 0.
    static double factory_trim(int code);
    // MPU6500/9250: ST_OTP = 2620 * 1.01^(code - 1), counts at +-2 g; 0 for code 0.
    static double mpu6500_factory_trim(int code);

    Mpu6050(const Mpu6050&) = delete;
    Mpu6050& operator=(const Mpu6050&) = delete;
    Mpu6050(Mpu6050&&) noexcept = default;
    Mpu6050& operator=(Mpu6050&&) noexcept = default;

private:
    Mpu6050(i2c::Device& device, AccelModel model, Sleeper sleeper);

    void write(Register reg, std::uint8_t value);
    void require_gyro(const char* what) const;
    std::string compare_gyro(std::span<const std::uint8_t> block, std::uint8_t user_control) const;
    void write_configuration(const Settings& settings);
    Eigen::Vector3d mean_counts(std::chrono::microseconds spacing);
    std::pair<Eigen::Vector3d, Eigen::Vector3d> self_test_means(std::uint8_t accel_config,
                                                                std::chrono::microseconds spacing);
    SelfTestResult measure_self_test_mpu6050();
    SelfTestResult measure_self_test_mpu6500();
    void describe(SelfTestResult& result) const;

    i2c::Device* device_;
    AccelModel model_;
    Sleeper sleeper_;
    Settings settings_{};
    bool configured_ = false;
    std::array<std::uint8_t, kMaxFifoFrames * kFrameBytes> fifo_buffer_{};
};

}  // namespace magcald::chip
