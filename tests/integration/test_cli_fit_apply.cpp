// `magcald fit` and `magcald apply`, the real binary on files made from the sensor model.
#include "cli_fixture.hpp"
#include "cli_process.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/io/calibration_store.hpp"

#include <gmock/gmock.h>

#include <algorithm>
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
                                           std::string(MAGCALD_TEST_DATA_DIR) + "/six_face_seed.csv", "--output",
                                           path("cal.conf")});
    ASSERT_EQ(fit.exit_code, 0) << fit.err;
    EXPECT_THAT(fit.err, HasSubstr("skipped 1 rows with -4096 (saturated)"));
    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_TRUE(cal.matrix.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    EXPECT_TRUE(cal.offset_ut.isApprox(Eigen::Vector3d(100, -50, 30) * 100.0 / 1090.0, 1e-12));
}

TEST_F(FitApply, GainIsUsedForTheConversionAndRecorded) {
    const ProcessResult fit = run_magcald({"fit", "--method", "seed", "--gain", "390", "--input",
                                           std::string(MAGCALD_TEST_DATA_DIR) + "/six_face_seed.csv", "--output",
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
                                           std::string(MAGCALD_TEST_DATA_DIR) + "/six_face_seed.csv", "--output",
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
