// `magcald fit` and `magcald apply`, the real binary on files made from the sensor model.
#include "cli_fixture.hpp"
#include "cli_process.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/io/calibration_store.hpp"
#include "test_paths.hpp"

#include <gmock/gmock.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <iomanip>
#include <numbers>
#include <sstream>

namespace magcald::test {
namespace {

using ::testing::HasSubstr;
using ::testing::MatchesRegex;
using ::testing::Not;

struct HeadingErrors {
    double max_deg = 0.0;
    double rms_deg = 0.0;
};

// Parses apply's CSV and compares its heading column with the truth.
HeadingErrors heading_errors(const std::string& apply_output, const std::vector<double>& truth) {
    const std::vector<std::string> lines = lines_of(apply_output);
    EXPECT_EQ(lines.size(), truth.size() + 1);
    HeadingErrors errors;
    for (std::size_t i = 1; i < lines.size() && i <= truth.size(); ++i) {
        const double heading = std::stod(lines[i].substr(lines[i].rfind(',') + 1));
        EXPECT_GE(heading, 0.0);
        EXPECT_LT(heading, 360.0);
        const double error = std::abs(heading_difference(heading, truth[i - 1]));
        errors.max_deg = std::max(errors.max_deg, error);
        errors.rms_deg += error * error;
    }
    errors.rms_deg = std::sqrt(errors.rms_deg / static_cast<double>(truth.size()));
    return errors;
}

class FitApply : public CliTest {
protected:
    // Fits `method` on a recording of a random sensor and applies it to level readings of the
    // same sensor; returns the heading errors of apply's output.
    HeadingErrors fit_and_apply(const std::string& method, bool whole_turn, std::uint64_t seed) {
        sim::SensorModel model = random_sensor_model(seed);
        const std::string samples = write("samples.csv", format_sample_csv(record_six_faces(model, whole_turn)));
        const ProcessResult fit =
            run_magcald({"fit", "--method", method, "--input", samples, "--output", path("cal.conf")});
        EXPECT_EQ(fit.exit_code, 0) << fit.err;
        const LevelRun level = record_level_headings(model, 5.0);
        const ProcessResult apply =
            run_magcald({"apply", "--calibration", path("cal.conf"), "--input", write("level.csv", level.csv)});
        EXPECT_EQ(apply.exit_code, 0) << apply.err;
        return heading_errors(apply.out, level.headings_deg);
    }
};

TEST_F(FitApply, SixFaceOnWholeTurnsGivesAccurateHeadings) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        const HeadingErrors errors = fit_and_apply("six-face", /*whole_turn=*/true, seed);
        EXPECT_LT(errors.max_deg, 0.5) << "seed " << seed;
        EXPECT_LT(errors.rms_deg, 0.2) << "seed " << seed;
    }
}

TEST_F(FitApply, SixFaceOnLabelledTurnsGivesAccurateHeadings) {
    const HeadingErrors errors = fit_and_apply("six-face", /*whole_turn=*/false, 4);
    EXPECT_LT(errors.max_deg, 0.5);
    EXPECT_LT(errors.rms_deg, 0.2);
}

TEST_F(FitApply, SeedIsUsableButLosesTheAxisGains) {
    const HeadingErrors seed = fit_and_apply("seed", /*whole_turn=*/false, 4);
    const HeadingErrors six = fit_and_apply("six-face", /*whole_turn=*/false, 4);
    EXPECT_LT(seed.max_deg, 6.0);
    EXPECT_GT(seed.rms_deg, 2.0 * six.rms_deg);
}

TEST_F(FitApply, WithoutCalibrationTheSameSensorIsFarOff) {
    // The error the calibration removes is large: the tests above would notice a no-op fit.
    sim::SensorModel model = random_sensor_model(1);
    const LevelRun level = record_level_headings(model, 5.0);
    const std::string identity = write("identity.conf", format_calibration(Calibration{}));
    const ProcessResult apply = run_magcald({"apply", "--calibration", identity, "--input", write("level.csv", level.csv)});
    ASSERT_EQ(apply.exit_code, 0) << apply.err;
    EXPECT_GT(heading_errors(apply.out, level.headings_deg).max_deg, 10.0);
}

TEST_F(FitApply, FitWritesAFileThatLoadsAndPrintsASummary) {
    sim::SensorModel model = random_sensor_model(5);
    const std::string samples = write("samples.csv", format_sample_csv(record_six_faces(model, true)));
    const ProcessResult fit = run_magcald({"fit", "--method", "six-face", "--input", samples, "--output", path("cal.conf")});
    ASSERT_EQ(fit.exit_code, 0) << fit.err;
    EXPECT_EQ(fit.err, "");
    EXPECT_THAT(fit.out, HasSubstr("method     six-face (432 samples from " + samples + ", gain 1090 LSB/G)\n"));
    EXPECT_THAT(fit.out, HasSubstr("\nmatrix     [ "));
    EXPECT_THAT(fit.out, HasSubstr(" uT (raw space)\n"));
    EXPECT_THAT(fit.out, HasSubstr("quality    field spread "));
    EXPECT_THAT(fit.out, HasSubstr("wrote      " + path("cal.conf") + "\n"));

    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.method, CalibrationMethod::SixFace);
    EXPECT_EQ(cal.chip, ChipModel::Hmc5883l);
    EXPECT_EQ(cal.gain_lsb_per_gauss, 1090.0);
    EXPECT_EQ(cal.quality.sample_count, 432);
    EXPECT_THAT(cal.date, MatchesRegex("20[0-9][0-9]-[01][0-9]-[0-3][0-9]T[0-2][0-9]:[0-5][0-9]:[0-6][0-9]Z"));
    EXPECT_LT((cal.offset_ut - model.errors().offset_ut).norm(), 0.1);
}

// The swapped +-x labels: a fit that mirrors every heading must not be called GOOD.
TEST_F(FitApply, SwappedFacesAreCalledMirroredWhereThePlaceIsGivenAndWarnedOfWhereNot) {
    sim::SensorModel model = random_sensor_model(6);
    Samples samples = record_six_faces(model, true);
    for (Sample& s : samples) {
        if (s.face == Face::PlusX) s.face = Face::MinusX;
        else if (s.face == Face::MinusX) s.face = Face::PlusX;
    }
    const std::string csv = write("swapped.csv", format_sample_csv(samples));
    // Central Europe: about 48 uT dipping 64 degrees, as the simulated 50 uT at 65.
    const ProcessResult placed = run_magcald({"fit", "--method", "six-face", "--input", csv, "--output",
                                              path("cal.conf"), "--latitude", "48", "--longitude", "10"});
    ASSERT_EQ(placed.exit_code, 0) << placed.err;
    EXPECT_THAT(placed.out, HasSubstr("verdict    REDO\n"));
    EXPECT_THAT(placed.out, HasSubstr("The vertical field points up in the corrected readings, but down at this place"));
    EXPECT_THAT(placed.out, HasSubstr("mirrors every heading"));
    EXPECT_GE(io::load_calibration(path("cal.conf")).quality.expected_heading_error_deg, 100.0);

    const ProcessResult unplaced =
        run_magcald({"fit", "--method", "six-face", "--input", csv, "--output", path("cal2.conf")});
    ASSERT_EQ(unplaced.exit_code, 0) << unplaced.err;
    // Turned over by half a turn with the field up: REDO without the place too (issue 26).
    EXPECT_THAT(unplaced.out, HasSubstr("verdict    REDO\n"));
    EXPECT_THAT(unplaced.out, HasSubstr("as it does only south of the magnetic equator"));
    EXPECT_THAT(unplaced.out, HasSubstr("Give the place (--latitude and --longitude"));
}

TEST_F(FitApply, TheVerdictNamesTheFaceRecordedNearSteel) {
    sim::SensorModel model = random_sensor_model(7);
    Samples samples = record_six_faces(model, true);
    // The -z face recorded with a magnet near the table: 6 uT more field, turning with the world.
    sim::SensorModel near_magnet(sim::WorldField{56.0, 65.0}, model.errors(), 1090.0, 8);
    Samples faces_near;
    for (const Sample& s : record_six_faces(near_magnet, true))
        if (s.face == Face::MinusZ) faces_near.push_back(s);
    std::erase_if(samples, [](const Sample& s) { return s.face == Face::MinusZ; });
    samples.insert(samples.end(), faces_near.begin(), faces_near.end());
    const ProcessResult fit = run_magcald({"fit", "--method", "six-face", "--input",
                                           write("near.csv", format_sample_csv(samples)), "--output", path("cal.conf")});
    ASSERT_EQ(fit.exit_code, 0) << fit.err;
    EXPECT_THAT(fit.out, Not(HasSubstr("verdict    GOOD")));
    EXPECT_THAT(fit.out, HasSubstr("Most of it is face -z: its circle is"));
    EXPECT_THAT(fit.out, HasSubstr("larger than the other faces'"));
}

TEST_F(FitApply, SeedOnThePapersWorkedExampleRecoversTheOffset) {
    const ProcessResult fit = run_magcald({"fit", "--method", "seed", "--input",
                                           std::string(magcald::test_paths::data_dir()) + "/six_face_seed.csv", "--output",
                                           path("cal.conf")});
    ASSERT_EQ(fit.exit_code, 0) << fit.err;
    EXPECT_THAT(fit.err, HasSubstr("skipped 1 rows with -4096 (saturated)"));
    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_TRUE(cal.matrix.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    EXPECT_TRUE(cal.offset_ut.isApprox(Eigen::Vector3d(100, -50, 30) * 100.0 / 1090.0, 1e-12));
}

TEST_F(FitApply, GainIsUsedForTheConversionAndRecorded) {
    const ProcessResult fit = run_magcald({"fit", "--method", "seed", "--gain", "390", "--input",
                                           std::string(magcald::test_paths::data_dir()) + "/six_face_seed.csv", "--output",
                                           path("cal.conf")});
    ASSERT_EQ(fit.exit_code, 0) << fit.err;
    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.gain_lsb_per_gauss, 390.0);
    EXPECT_TRUE(cal.offset_ut.isApprox(Eigen::Vector3d(100, -50, 30) * 100.0 / 390.0, 1e-12));
}

TEST_F(FitApply, MissingFaceIsRefusedWithTheReasonAndNoFileWritten) {
    sim::SensorModel model = random_sensor_model(6);
    Samples samples = record_six_faces(model, true);
    std::erase_if(samples, [](const Sample& s) { return s.face == Face::MinusY; });
    const ProcessResult fit = run_magcald({"fit", "--method", "six-face", "--input",
                                           write("samples.csv", format_sample_csv(samples)), "--output", path("cal.conf")});
    EXPECT_EQ(fit.exit_code, 1);
    EXPECT_THAT(fit.err, HasSubstr("magcald: the six-face fit refused " + path("samples.csv")));
    EXPECT_THAT(fit.err, HasSubstr("face -y is missing"));
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
}

TEST_F(FitApply, BadSampleFileIsReportedWithLineAndColumn) {
    const std::string samples = write("samples.csv", "x,y,z,face\n1,2,3,+x\n1,2,oops,+x\n");
    const ProcessResult fit = run_magcald({"fit", "--method", "seed", "--input", samples, "--output", path("cal.conf")});
    EXPECT_EQ(fit.exit_code, 1);
    EXPECT_EQ(fit.err, "magcald: " + samples + ":3: column z: 'oops' is not a finite number\n");
}

TEST_F(FitApply, MissingInputFileNamesThePath) {
    const ProcessResult fit =
        run_magcald({"fit", "--method", "seed", "--input", path("nope.csv"), "--output", path("cal.conf")});
    EXPECT_EQ(fit.exit_code, 1);
    EXPECT_THAT(fit.err, HasSubstr(path("nope.csv")));
    EXPECT_THAT(fit.err, HasSubstr("No such file or directory"));
}

TEST_F(FitApply, KeepBackupKeepsThePreviousCalibration) {
    const std::string old_text = format_calibration(Calibration{});
    write("cal.conf", old_text);
    const ProcessResult fit = run_magcald({"fit", "--method", "seed", "--keep-backup", "--input",
                                           std::string(magcald::test_paths::data_dir()) + "/six_face_seed.csv", "--output",
                                           path("cal.conf")});
    ASSERT_EQ(fit.exit_code, 0) << fit.err;
    EXPECT_EQ(io::read_file(path("cal.conf.bak")), old_text);
    EXPECT_EQ(io::load_calibration(path("cal.conf")).method, CalibrationMethod::Seed);
}

// Free-rotation rows (empty face): the sensor at `count` uniformly random orientations.
Samples record_free_rotation(sim::SensorModel& model, int count, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    Samples samples;
    for (int i = 0; i < count; ++i) {
        model.set_orientation(Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized());
        samples.push_back(Sample{model.sample_counts(), std::nullopt, std::nullopt});
    }
    return samples;
}

class FitAuto : public FitApply {
protected:
    // Runs fit --method auto on `samples`; the calibration it wrote, its heading errors on level
    // readings of the same sensor, and what it printed.
    struct Result {
        ProcessResult fit;
        Calibration cal;
        HeadingErrors errors;
    };
    Result fit_auto(sim::SensorModel& model, const Samples& samples, const std::vector<std::string>& extra = {}) {
        Result r;
        std::vector<std::string> args{"fit",      "--method", "auto", "--input", write("samples.csv", format_sample_csv(samples)),
                                      "--output", path("cal.conf")};
        args.insert(args.end(), extra.begin(), extra.end());
        r.fit = run_magcald(args);
        EXPECT_EQ(r.fit.exit_code, 0) << r.fit.err;
        if (r.fit.exit_code != 0) return r;
        r.cal = io::load_calibration(path("cal.conf"));
        const LevelRun level = record_level_headings(model, 5.0);
        const ProcessResult apply =
            run_magcald({"apply", "--calibration", path("cal.conf"), "--input", write("level.csv", level.csv)});
        EXPECT_EQ(apply.exit_code, 0) << apply.err;
        r.errors = heading_errors(apply.out, level.headings_deg);
        return r;
    }
};

TEST_F(FitAuto, MixedRowsChooseHybridAndSayWhy) {
    sim::SensorModel model = random_sensor_model(11);
    Samples samples = record_free_rotation(model, 600, 11);
    const Samples faces = record_six_faces(model, /*whole_turn=*/true);
    samples.insert(samples.end(), faces.begin(), faces.end());
    const Result r = fit_auto(model, samples);
    EXPECT_THAT(r.fit.out, HasSubstr("auto chose hybrid: 600 free-rotation rows and 432 face rows on 6 faces"));
    EXPECT_THAT(r.fit.out, HasSubstr("the faces the rotation to the body"));
    EXPECT_THAT(r.fit.out, HasSubstr("method     hybrid (")) << "the report names the method chosen, not auto";
    EXPECT_THAT(r.fit.out, HasSubstr("mounting rotation "));
    EXPECT_EQ(r.cal.method, CalibrationMethod::Hybrid);
    EXPECT_LT(r.errors.rms_deg, 0.2);
}

TEST_F(FitAuto, FaceRowsOnlyChooseSixFace) {
    sim::SensorModel model = random_sensor_model(12);
    const Result r = fit_auto(model, record_six_faces(model, /*whole_turn=*/true));
    EXPECT_THAT(r.fit.out, HasSubstr("auto chose six-face: 432 face rows on 6 faces and no free-rotation rows"));
    EXPECT_EQ(r.cal.method, CalibrationMethod::SixFace);
    EXPECT_LT(r.errors.rms_deg, 0.2);
}

TEST_F(FitAuto, FreeRowsOnlyChooseTheEllipsoidAndNameItsLimit) {
    sim::SensorModel model = random_sensor_model(13);
    const Result r = fit_auto(model, record_free_rotation(model, 600, 13));
    EXPECT_THAT(r.fit.out, HasSubstr("auto chose ellipsoid: 600 free-rotation rows and no face rows"));
    EXPECT_THAT(r.fit.out, HasSubstr("the sensor's tilt in the body stays"));
    EXPECT_THAT(r.fit.out, HasSubstr("% of the direction sphere, "));
    EXPECT_EQ(r.cal.method, CalibrationMethod::Ellipsoid);
    // No gravity reference: the 1-degree mount error of the random sensor stays, costing about
    // tan(65) = 2.1 degrees of heading per degree of tilt; far better than none, worse than the faces.
    EXPECT_LT(r.errors.rms_deg, 5.0);
}

TEST_F(FitAuto, ARefusedBetterMethodIsNamedInTheReason) {
    // A single face beside the free rows: hybrid needs two turned body axes, six-face all six.
    sim::SensorModel model = random_sensor_model(14);
    Samples samples = record_free_rotation(model, 600, 14);
    Samples faces = record_six_faces(model, /*whole_turn=*/true);
    std::erase_if(faces, [](const Sample& s) { return s.face != Face::PlusZ; });
    samples.insert(samples.end(), faces.begin(), faces.end());
    const Result r = fit_auto(model, samples);
    EXPECT_THAT(r.fit.out, HasSubstr("auto chose ellipsoid: "));
    EXPECT_THAT(r.fit.out, HasSubstr("hybrid refused: "));
    EXPECT_THAT(r.fit.out, HasSubstr("six-face refused: "));
    EXPECT_EQ(r.cal.method, CalibrationMethod::Ellipsoid);
}

TEST_F(FitAuto, NothingUsableIsRefusedNamingEveryMethodTried) {
    sim::SensorModel model = random_sensor_model(15);
    Samples samples;
    for (int i = 0; i < 100; ++i) {  // one turn about one axis: a flat circle, and no faces
        model.set_orientation(sim::level_orientation(3.6 * i));
        samples.push_back(Sample{model.sample_counts(), std::nullopt, std::nullopt});
    }
    const ProcessResult fit = run_magcald({"fit", "--method", "auto", "--input",
                                           write("samples.csv", format_sample_csv(samples)), "--output", path("cal.conf")});
    EXPECT_EQ(fit.exit_code, 1);
    EXPECT_THAT(fit.err, HasSubstr("the auto fit refused"));
    EXPECT_THAT(fit.err, HasSubstr("ellipsoid refused: the readings lie in one plane"));
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
}

TEST_F(FitApply, ApplyOutputFormat) {
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;  // an offset is a calibration, not identity
    cal.offset_ut = Eigen::Vector3d(10, 0, 0);
    const std::string cal_path = write("cal.conf", format_calibration(cal));
    // 1090 counts = 100 uT. Row 2 has no horizontal field (no heading); row 3 is saturated.
    const std::string input = write("raw.csv", "# raw\nx,y,z\n1090,109,0\n109,0,545\n-4096,0,0\n0,-1090,0\n");
    const ProcessResult apply = run_magcald({"apply", "--calibration", cal_path, "--input", input});
    ASSERT_EQ(apply.exit_code, 0) << apply.err;
    EXPECT_EQ(apply.out,
              "x,y,z,magnitude,heading\n"
              "90.0000,10.0000,0.0000,90.5539,6.3402\n"
              "0.0000,0.0000,50.0000,50.0000,\n"
              "-10.0000,-100.0000,0.0000,100.4988,264.2894\n");
    EXPECT_EQ(apply.err, "magcald: " + input + ": skipped 1 rows with -4096 (saturated)\n");
}

TEST_F(FitApply, ApplyWritesTheOutputFileWhenAsked) {
    const std::string cal_path = write("cal.conf", format_calibration(Calibration{}));
    const std::string input = write("raw.csv", "x,y,z\n100,200,300\n");
    const ProcessResult to_stdout = run_magcald({"apply", "--calibration", cal_path, "--input", input});
    const ProcessResult to_file =
        run_magcald({"apply", "--calibration", cal_path, "--input", input, "--output", path("out.csv")});
    ASSERT_EQ(to_file.exit_code, 0) << to_file.err;
    EXPECT_EQ(to_file.out, "");
    EXPECT_EQ(io::read_file(path("out.csv")), to_stdout.out);
}

TEST_F(FitApply, BadCalibrationFileIsReportedWithKeyAndLine) {
    std::string text = format_calibration(Calibration{});
    text += "Offset=1 2 3\n";
    const std::string cal_path = write("cal.conf", text);
    const ProcessResult apply = run_magcald({"apply", "--calibration", cal_path, "--input", write("raw.csv", "x,y,z\n")});
    EXPECT_EQ(apply.exit_code, 1);
    EXPECT_THAT(apply.err, MatchesRegex("magcald: .*cal\\.conf:[0-9]+: duplicate key 'Offset'\n"));
}

// ---- The accelerometer's columns ax, ay, az (issue 19) ----

// A known accelerometer: raw_g = S f + o for the body's specific force f (scale and cross-axis,
// and a 1.5-degree misalignment, in S; offsets of tens of mg, as an MPU6050 has).
struct AccelCsvTruth {
    Eigen::Matrix3d s;
    Eigen::Vector3d o;
    Eigen::Vector3d raw_g(const Eigen::Vector3d& f) const { return s * f + o; }
};

Eigen::Matrix3d accel_csv_rotation(int axis, double degrees) {
    return Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

AccelCsvTruth accel_csv_truth() {
    Eigen::Matrix3d k;
    k << 1.021, 0.012, -0.008, -0.006, 0.984, 0.015, 0.010, -0.011, 1.013;
    const Eigen::Matrix3d misalignment =
        Eigen::AngleAxisd(1.5 * std::numbers::pi / 180.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    return {k * misalignment, Eigen::Vector3d(0.052, -0.031, 0.078)};
}

// The six faces' rows with each row's accelerometer reading: the face axis up is the body's
// specific force (1 g), scattered about it by +-2 mg from row to row (zero on average).
Samples accel_csv_face_rows(sim::SensorModel& model, const AccelCsvTruth& truth) {
    Samples samples = record_six_faces(model, /*whole_turn=*/true);
    for (std::size_t i = 0; i < samples.size(); ++i) {
        Eigen::Vector3d up = Eigen::Vector3d::Zero();
        up[face_axis(*samples[i].face)] = face_sign(*samples[i].face);
        samples[i].accel_g = truth.raw_g(up) + (i % 2 == 0 ? 1.0 : -1.0) * Eigen::Vector3d(0.002, -0.001, 0.0015);
    }
    return samples;
}

std::vector<std::string> accel_csv_cells(const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    return cells;
}

TEST_F(FitApply, FitWithAccelChipRecoversTheAccelerometerFromTheFaceRows) {
    sim::SensorModel model = random_sensor_model(8);
    const AccelCsvTruth truth = accel_csv_truth();
    const Samples samples = accel_csv_face_rows(model, truth);
    const std::string csv = write("samples.csv", format_sample_csv(samples));
    const ProcessResult fit = run_magcald(
        {"fit", "--method", "six-face", "--accel-chip", "mpu6050", "--input", csv, "--output", path("cal.conf")});
    ASSERT_EQ(fit.exit_code, 0) << fit.err;
    EXPECT_EQ(fit.err, "");
    EXPECT_THAT(fit.out, HasSubstr("Accelerometer: MPU6050 calibrated on the six faces: residual 0.0 mg, expected "
                                   "tilt error "));
    const Calibration cal = io::load_calibration(path("cal.conf"));
    ASSERT_TRUE(cal.accel.has_value());
    EXPECT_EQ(cal.accel->model, AccelModel::Mpu6050);
    EXPECT_LT((cal.accel->matrix - truth.s.inverse()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((cal.accel->offset_g - truth.o).cwiseAbs().maxCoeff(), 1e-9);

    // The magnetometer's part is the fit of the same rows without the columns.
    Samples without = samples;
    for (Sample& s : without) s.accel_g.reset();
    const ProcessResult plain = run_magcald({"fit", "--method", "six-face", "--input",
                                             write("plain.csv", format_sample_csv(without)), "--output", "-"});
    ASSERT_EQ(plain.exit_code, 0) << plain.err;
    const Calibration plain_cal = parse_calibration(plain.out, "plain");
    EXPECT_FALSE(plain_cal.accel.has_value());
    EXPECT_EQ(cal.matrix, plain_cal.matrix);
    EXPECT_EQ(cal.offset_ut, plain_cal.offset_ut);
}

TEST_F(FitApply, FitWithoutAccelChipSaysOnceTheColumnsAreNotFitted) {
    sim::SensorModel model = random_sensor_model(8);
    const std::string csv = write("samples.csv", format_sample_csv(accel_csv_face_rows(model, accel_csv_truth())));
    const ProcessResult fit =
        run_magcald({"fit", "--method", "six-face", "--input", csv, "--output", path("cal.conf")});
    ASSERT_EQ(fit.exit_code, 0) << fit.err;
    EXPECT_EQ(fit.err, "magcald: " + csv +
                           ": the accelerometer columns (ax, ay, az) are not fitted: a calibration names the "
                           "accelerometer it belongs to; give --accel-chip (MPU6050, MPU6500, MPU9250, ADXL345) to "
                           "calibrate it too\n");
    EXPECT_THAT(fit.out, Not(HasSubstr("Accelerometer")));
    EXPECT_FALSE(io::load_calibration(path("cal.conf")).accel.has_value());
}

TEST_F(FitApply, FitWithAccelChipSaysWhyTheAccelerometerIsNotCalibratedAndKeepsTheMagnetometer) {
    sim::SensorModel model = random_sensor_model(8);
    Samples samples = accel_csv_face_rows(model, accel_csv_truth());
    for (Sample& s : samples)
        if (s.face == Face::MinusY) s.accel_g.reset();  // -y recorded with no accelerometer reading
    const ProcessResult missing_face = run_magcald({"fit", "--method", "six-face", "--accel-chip", "ADXL345", "--input",
                                                    write("samples.csv", format_sample_csv(samples)), "--output",
                                                    path("cal.conf")});
    ASSERT_EQ(missing_face.exit_code, 0) << missing_face.err;
    EXPECT_THAT(missing_face.out, HasSubstr("Accelerometer: not calibrated (the six-position calibration needs each "
                                            "face up at least once"));
    EXPECT_THAT(missing_face.out, HasSubstr("no pose with -y up); the magnetometer's calibration stands.\n"));
    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_FALSE(cal.accel.has_value());
    EXPECT_EQ(cal.method, CalibrationMethod::SixFace);

    for (Sample& s : samples) s.accel_g.reset();
    const std::string plain = write("plain.csv", format_sample_csv(samples));
    const ProcessResult no_columns = run_magcald(
        {"fit", "--method", "six-face", "--accel-chip", "MPU9250", "--input", plain, "--output", path("cal2.conf")});
    ASSERT_EQ(no_columns.exit_code, 0) << no_columns.err;
    EXPECT_THAT(no_columns.out, HasSubstr("Accelerometer: not calibrated (" + plain +
                                          " has no accelerometer readings: columns ax, ay, az)"));

    const ProcessResult unknown = run_magcald(
        {"fit", "--method", "six-face", "--accel-chip", "LIS3DH", "--input", plain, "--output", path("cal3.conf")});
    EXPECT_NE(unknown.exit_code, 0);
    EXPECT_THAT(unknown.err, HasSubstr("--accel-chip"));
    EXPECT_FALSE(std::filesystem::exists(path("cal3.conf")));
}

// Tilted rows through a known calibration (magnetometer and accelerometer): apply's pitch, roll
// and tilt_heading against the body's orientation, taken from rotation matrices here.
class ApplyTilt : public FitApply {
protected:
    struct Pose {
        Eigen::Matrix3d body_to_world;  // world x north, y west, z up
        double pitch_deg, roll_deg;
    };
    // heading clockwise from north, then pitch nose up, then roll right side down.
    static Pose pose(double heading_deg, double pitch_deg, double roll_deg) {
        return {accel_csv_rotation(2, -heading_deg) * accel_csv_rotation(1, -pitch_deg) *
                    accel_csv_rotation(0, roll_deg),
                pitch_deg, roll_deg};
    }
    // The heading of the body's x axis, from its direction in the world.
    static double true_heading_deg(const Pose& p) {
        const Eigen::Vector3d forward = p.body_to_world.col(0);
        const double deg = std::atan2(-forward.y(), forward.x()) * 180.0 / std::numbers::pi;
        return deg < 0.0 ? deg + 360.0 : deg;
    }

    void SetUp() override {
        FitApply::SetUp();
        cal_.method = CalibrationMethod::SixFace;
        cal_.matrix = Eigen::Vector3d(1.05, 0.95, 1.0).asDiagonal();
        cal_.offset_ut = Eigen::Vector3d(5, -3, 2);
        const double pitches[] = {-40, -15, 0, 20, 45};
        const double rolls[] = {-50, -20, 10, 35};
        // 48 uT dipping 64 degrees, as in central Europe.
        const double dip = 64.0 * std::numbers::pi / 180.0;
        const Eigen::Vector3d field_world = 48.0 * Eigen::Vector3d(std::cos(dip), 0.0, -std::sin(dip));
        std::ostringstream csv;
        csv << std::setprecision(17) << "x,y,z,ax,ay,az\n";
        for (int i = 0; i < 24; ++i) {
            poses_.push_back(pose(15.0 * i + 7.0, pitches[i % 5], rolls[i % 4]));
            const Eigen::Matrix3d world_to_body = poses_.back().body_to_world.transpose();
            // The raw field the calibration corrects back to the body's, in counts at 1090 LSB/G.
            const Eigen::Vector3d counts =
                (cal_.matrix.inverse() * (world_to_body * field_world) + cal_.offset_ut) * 1090.0 / 100.0;
            const Eigen::Vector3d raw_g = truth_.raw_g(world_to_body * Eigen::Vector3d::UnitZ());
            csv << counts.x() << ',' << counts.y() << ',' << counts.z() << ',' << raw_g.x() << ',' << raw_g.y() << ','
                << raw_g.z() << '\n';
        }
        csv << "100,0,-400,,,\n";  // a row read without the accelerometer
        rows_ = write("tilted.csv", csv.str());
    }

    // apply's output rows, checked for shape; the last (no reading) checked here too.
    std::vector<std::vector<std::string>> apply_rows(const Calibration& cal, ProcessResult& apply) {
        apply = run_magcald({"apply", "--calibration", write("cal.conf", format_calibration(cal)), "--input", rows_});
        EXPECT_EQ(apply.exit_code, 0) << apply.err;
        const std::vector<std::string> lines = lines_of(apply.out);
        EXPECT_EQ(lines.size(), poses_.size() + 2);
        if (lines.size() != poses_.size() + 2) return {};
        EXPECT_EQ(lines[0], "x,y,z,magnitude,heading,pitch,roll,tilt_heading");
        EXPECT_TRUE(lines.back().ends_with(",,,")) << lines.back();
        EXPECT_EQ(accel_csv_cells(lines.back()).size(), 8u);
        std::vector<std::vector<std::string>> rows;
        for (std::size_t i = 1; i + 1 < lines.size(); ++i) rows.push_back(accel_csv_cells(lines[i]));
        return rows;
    }

    AccelCsvTruth truth_ = accel_csv_truth();
    Calibration cal_;
    std::vector<Pose> poses_;
    std::string rows_;
};

TEST_F(ApplyTilt, GivesTheTrueTiltCompensatedHeadingThroughTheAccelerometersCalibration) {
    Calibration cal = cal_;
    cal.accel = AccelCalibration{truth_.s.inverse(), truth_.o, AccelModel::Mpu6050, 0.01};
    ProcessResult apply;
    const auto rows = apply_rows(cal, apply);
    ASSERT_EQ(rows.size(), poses_.size());
    EXPECT_EQ(apply.err, "");
    double worst_level_deg = 0.0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        ASSERT_EQ(rows[i].size(), 8u) << i;
        EXPECT_NEAR(std::stod(rows[i][5]), poses_[i].pitch_deg, 1e-3) << i;
        EXPECT_NEAR(std::stod(rows[i][6]), poses_[i].roll_deg, 1e-3) << i;
        ASSERT_FALSE(rows[i][7].empty()) << i;
        EXPECT_NEAR(heading_difference(std::stod(rows[i][7]), true_heading_deg(poses_[i])), 0.0, 1e-3) << i;
        worst_level_deg =
            std::max(worst_level_deg, std::abs(heading_difference(std::stod(rows[i][4]), true_heading_deg(poses_[i]))));
    }
    // The level formula's heading column is kept, and on these tilts far off: the test sees the tilt.
    EXPECT_GT(worst_level_deg, 20.0);
}

TEST_F(ApplyTilt, WithoutTheAccelerometersCalibrationUsesTheRawReadingAndSaysSo) {
    ProcessResult apply;
    const auto rows = apply_rows(cal_, apply);
    ASSERT_EQ(rows.size(), poses_.size());
    EXPECT_EQ(apply.err, "magcald: " + path("cal.conf") +
                             " has no accelerometer calibration: pitch, roll and tilt_heading are from the raw ax, "
                             "ay, az (uncalibrated)\n");
    double worst_deg = 0.0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        // The raw reading's own pitch: what an uncalibrated apply must show.
        const Eigen::Vector3d raw_g = truth_.raw_g(poses_[i].body_to_world.transpose() * Eigen::Vector3d::UnitZ());
        const double raw_pitch =
            std::atan2(raw_g.x(), std::hypot(raw_g.y(), raw_g.z())) * 180.0 / std::numbers::pi;
        EXPECT_NEAR(std::stod(rows[i][5]), raw_pitch, 1e-3) << i;
        if (!rows[i][7].empty())
            worst_deg = std::max(worst_deg,
                                 std::abs(heading_difference(std::stod(rows[i][7]), true_heading_deg(poses_[i]))));
    }
    // 50-80 mg of offset tilt the vertical by degrees, and the dip turns that into more heading.
    EXPECT_GT(worst_deg, 2.0);
}

TEST_F(FitApply, ApplyWithEmptyAccelColumnsAddsEmptyTiltCells) {
    const std::string cal_path = write("cal.conf", format_calibration(Calibration{}));
    const std::string input = write("raw.csv", "x,y,z,ax,ay,az\n1090,0,0,,,\n0,1090,-545,0,0,1\n");
    const ProcessResult apply = run_magcald({"apply", "--calibration", cal_path, "--input", input});
    ASSERT_EQ(apply.exit_code, 0) << apply.err;
    // Level (1 g along z): pitch and roll 0, the tilt-compensated heading the level one (north on
    // the left: facing east).
    EXPECT_EQ(apply.out,
              "x,y,z,magnitude,heading,pitch,roll,tilt_heading\n"
              "100.0000,0.0000,0.0000,100.0000,0.0000,,,\n"
              "0.0000,100.0000,-50.0000,111.8034,90.0000,0.0000,0.0000,90.0000\n");
}

// Issue 26: a person who stops after +z -z +x (faces on two axes). Without the place the hybrid
// fit cannot tell a half turn about y from a field dipping the other way and refuses, naming
// both ways out, and auto falls back to the ellipsoid; with the place the dip decides, and the
// heading is right (it was mirrored, 104 degrees RMS, under a GOOD verdict).
TEST_F(FitAuto, FacesOnTwoAxesNeedThePlaceAndAreNeverMirrored) {
    sim::SensorModel model = random_sensor_model(15);
    Samples samples = record_free_rotation(model, 600, 15);
    Samples faces = record_six_faces(model, /*whole_turn=*/true);
    std::erase_if(faces, [](const Sample& s) { return s.face != Face::PlusZ && s.face != Face::MinusZ && s.face != Face::PlusX; });
    samples.insert(samples.end(), faces.begin(), faces.end());
    const Result unplaced = fit_auto(model, samples);
    EXPECT_THAT(unplaced.fit.out, HasSubstr("auto chose ellipsoid: "));
    EXPECT_THAT(unplaced.fit.out, HasSubstr("hybrid refused: hybrid: the faces lie on the x and z axes only"));
    EXPECT_THAT(unplaced.fit.out, HasSubstr("record a face on the y axis (+y or -y), or give the place"));
    EXPECT_EQ(unplaced.cal.method, CalibrationMethod::Ellipsoid);
    EXPECT_LT(unplaced.errors.rms_deg, 5.0);  // the ellipsoid's own tilt limit, no mirror

    // Central Europe: about 48 uT dipping 64 degrees, as the simulated 50 uT at 65.
    const Result placed = fit_auto(model, samples, {"--latitude", "48", "--longitude", "10"});
    EXPECT_THAT(placed.fit.out, HasSubstr("auto chose hybrid: "));
    EXPECT_EQ(placed.cal.method, CalibrationMethod::Hybrid);
    EXPECT_LT(placed.errors.rms_deg, 0.5);
}

}  // namespace
}  // namespace magcald::test
