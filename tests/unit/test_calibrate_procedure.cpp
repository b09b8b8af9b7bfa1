#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/sim/sensor_model.hpp"
#include "test_procedure_support.hpp"

#include <fmt/core.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <random>

namespace magcald::cli {
namespace {

using Kind = Notice::Kind;
using test::has;

// A simulated brick the tests put in poses and read from, as a user would.
class Brick {
public:
    Brick() : model_(sim::WorldField{}, make_errors(), kDefaultGainLsbPerGauss, 7) {}

    void pose(Face face, double turn_deg, const Eigen::Vector3d& tilt_deg = Eigen::Vector3d::Zero()) {
        model_.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn_deg, tilt_deg));
    }
    RawReading read() { return {model_.sample_counts(), false, std::nullopt}; }

private:
    static sim::SensorErrors make_errors() {
        std::mt19937_64 rng(11);
        return sim::random_sensor({}, rng);
    }
    sim::SensorModel model_;
};

ProcedureOptions seed_options() {
    ProcedureOptions options;
    options.method = CalibrationMethod::Seed;
    options.samples_per_position = 50;
    return options;
}

ProcedureOptions turn_options() {
    ProcedureOptions options;
    options.method = CalibrationMethod::SixFace;
    return options;
}

// Feeds still readings until the step is taken or rejected (or 400 readings pass).
std::vector<Notice> hold_still(Procedure& procedure, Brick& brick, int max_readings = 400) {
    std::vector<Notice> seen;
    const std::size_t start = procedure.step_index();
    for (int i = 0; i < max_readings; ++i) {
        procedure.feed(brick.read());
        for (auto& n : procedure.take_notices()) seen.push_back(n);
        if (!seen.empty() || procedure.step_index() != start) break;
    }
    return seen;
}

// Feeds readings of the brick as it is, a window's worth (20) and then until the procedure
// sees it still (at most 400): until the new pose fills the window, the old readings can
// hide a small move.
void settle(Procedure& procedure, Brick& brick) {
    for (int i = 0; i < 20; ++i) procedure.feed(brick.read());
    for (int i = 0; i < 400 && !procedure.live_still(); ++i) procedure.feed(brick.read());
}

// Puts the brick in the pose, lets it settle and presses Enter, as a person does.
void pose_and_press_enter(Procedure& procedure, Brick& brick, Face face, double turn) {
    brick.pose(face, turn);
    settle(procedure, brick);
    procedure.press(Key::Take);
}

std::vector<Notice> take_position(Procedure& procedure, Brick& brick, Face face, double turn) {
    pose_and_press_enter(procedure, brick, face, turn);
    return hold_still(procedure, brick);
}

// Turns the brick on `face` from 0 degrees until the step ends or a notice comes (two turns at most).
std::vector<Notice> keep_turning(Procedure& procedure, Brick& brick, Face face, double step_deg = 1.0) {
    std::vector<Notice> seen;
    const std::size_t start = procedure.step_index();
    for (double deg = 0; deg < 720 && procedure.step_index() == start; deg += step_deg) {
        brick.pose(face, deg);
        procedure.feed(brick.read());
        for (auto& n : procedure.take_notices()) seen.push_back(n);
        if (!seen.empty()) break;
    }
    return seen;
}

std::vector<Notice> turn_face(Procedure& procedure, Brick& brick, Face face, double step_deg = 1.0) {
    pose_and_press_enter(procedure, brick, face, 0);
    return keep_turning(procedure, brick, face, step_deg);
}

// Turns these faces in order, each of which must be taken (ASSERT_NO_FATAL_FAILURE around it).
void take_turns(Procedure& procedure, Brick& brick, std::initializer_list<Face> faces) {
    for (Face face : faces) ASSERT_TRUE(has(turn_face(procedure, brick, face), Kind::Taken)) << face_name(face);
}

TEST(CalibrateProcedure, SeedAsksForTwoPositionsOnEachOfSixFaces) {
    Procedure procedure(seed_options());
    ASSERT_EQ(procedure.steps().size(), 12u);
    EXPECT_EQ(procedure.steps()[0].face, Face::PlusZ);
    EXPECT_EQ(procedure.steps()[1].turn_deg(), 180.0);
    Procedure turns(turn_options());
    ASSERT_EQ(turns.steps().size(), 6u);
    EXPECT_FALSE(turns.steps()[3].turn_deg().has_value());
}

TEST(CalibrateProcedure, ACompleteSeedRunRecordsEveryAveragedReadingWithFaceAndTurn) {
    Brick brick;
    Procedure procedure(seed_options());
    for (const auto& step : std::vector<Step>(procedure.steps())) {
        const auto notices = take_position(procedure, brick, step.face, *step.turn_deg());
        ASSERT_TRUE(has(notices, Kind::Taken)) << face_name(step.face) << " " << step.position << ": "
                                               << (notices.empty() ? "none" : notices.front().message);
    }
    EXPECT_EQ(procedure.phase(), Phase::Review);
    const Samples samples = procedure.samples();
    ASSERT_EQ(samples.size(), 12u * 50u);
    EXPECT_EQ(samples.front().face, Face::PlusZ);
    EXPECT_EQ(samples.front().turn_deg, 0.0);
    EXPECT_EQ(samples.back().face, Face::MinusY);
    EXPECT_EQ(samples.back().turn_deg, 180.0);
}

TEST(CalibrateProcedure, WaitsForStillnessBeforeMeasuring) {
    Brick brick;
    Procedure procedure(seed_options());
    // Enter pressed while the brick is still being turned: nothing is measured until it rests.
    procedure.press(Key::Take);
    for (int deg = 0; deg < 60; deg += 3) {
        brick.pose(Face::PlusZ, deg);
        procedure.feed(brick.read());
    }
    EXPECT_EQ(procedure.phase(), Phase::Settling);
    EXPECT_TRUE(has(hold_still(procedure, brick), Kind::Taken));
}

// A brick turned slowly (0.05 degrees a reading) keeps each window of readings tight, but a
// measurement would see its mean move: the indicator says "moving", Enter waits (Settling)
// instead of measuring and throwing the position away, and the measurement starts once it rests.
TEST(CalibrateProcedure, TheStillIndicatorAgreesWithTheMeasurement) {
    Brick brick;
    Procedure procedure(seed_options());
    double turn = 0.0;
    for (int i = 0; i < 200; ++i, turn += 0.05) {
        brick.pose(Face::PlusZ, turn);
        procedure.feed(brick.read());
        ASSERT_FALSE(procedure.live_still()) << "reading " << i << ": spread ratio " << procedure.live_spread_ratio();
    }
    EXPECT_LT(procedure.live_spread_ratio(), 1.0) << "the window alone would call this still";
    procedure.press(Key::Take);
    std::vector<Notice> seen;
    for (int i = 0; i < 200; ++i, turn += 0.05) {
        brick.pose(Face::PlusZ, turn);
        procedure.feed(brick.read());
        for (auto& n : procedure.take_notices()) seen.push_back(n);
    }
    EXPECT_FALSE(has(seen, Kind::Moved)) << "nothing was measured, so nothing is thrown away";
    EXPECT_EQ(procedure.phase(), Phase::Settling);
    const auto rest = hold_still(procedure, brick);
    EXPECT_TRUE(has(rest, Kind::Taken)) << (rest.empty() ? "no notice" : rest.front().message);
}

std::vector<Notice> notices_of(Procedure& procedure, Kind kind) {
    std::vector<Notice> out;
    for (auto& n : procedure.take_notices()) {
        if (n.kind == kind) out.push_back(n);
    }
    return out;
}

// Enter pressed again while a step is under way changes nothing but says how far it is.
TEST(CalibrateProcedure, EnterDuringAStepSaysWhatIsLeft) {
    Brick brick;
    Procedure seed(seed_options());
    pose_and_press_enter(seed, brick, Face::PlusZ, 0);
    for (int i = 0; i < 10; ++i) seed.feed(brick.read());
    ASSERT_EQ(seed.phase(), Phase::Measuring);
    seed.press(Key::Take);
    auto told = notices_of(seed, Kind::Nothing);
    ASSERT_EQ(told.size(), 1u);
    EXPECT_NE(told[0].message.find("10 of 50 readings"), std::string::npos) << told[0].message;
    EXPECT_EQ(seed.phase(), Phase::Measuring);
    EXPECT_TRUE(has(hold_still(seed, brick), Kind::Taken));

    Procedure turns(turn_options());
    pose_and_press_enter(turns, brick, Face::PlusZ, 0);
    ASSERT_EQ(turns.phase(), Phase::Turning);
    for (int deg = 0; deg < 120; ++deg) {
        brick.pose(Face::PlusZ, deg);
        turns.feed(brick.read());
    }
    const double done = turns.progress();
    turns.press(Key::Take);
    told = notices_of(turns, Kind::Nothing);
    ASSERT_EQ(told.size(), 1u);
    EXPECT_GT(done, 0.2);
    EXPECT_LT(done, 0.5);
    EXPECT_NE(told[0].message.find(fmt::format("{:.0f} % done", std::floor(100 * done))), std::string::npos)
        << told[0].message;
    EXPECT_EQ(turns.phase(), Phase::Turning) << "the turn goes on";
    EXPECT_GE(turns.progress(), done);
}

// Enter for a whole turn, then nothing turns: after a few seconds of readings the person is
// told, once, what to do; the turn then goes on as usual.
TEST(CalibrateProcedure, ATurnThatDoesNotTurnIsToldSoOnce) {
    Brick brick;
    Procedure procedure(turn_options());
    pose_and_press_enter(procedure, brick, Face::PlusZ, 0);
    for (int i = 0; i < procedure.options().not_turning_readings - 1; ++i) procedure.feed(brick.read());
    EXPECT_TRUE(notices_of(procedure, Kind::Nothing).empty()) << "not before the readings it waits for";
    for (int i = 0; i < 300; ++i) procedure.feed(brick.read());
    const auto told = notices_of(procedure, Kind::Nothing);
    ASSERT_EQ(told.size(), 1u) << "told once, not at every reading";
    EXPECT_NE(told[0].message.find("Nothing is turning"), std::string::npos) << told[0].message;
    EXPECT_NE(told[0].message.find("face +z up"), std::string::npos) << told[0].message;
    EXPECT_TRUE(has(keep_turning(procedure, brick, Face::PlusZ), Kind::Taken));
}

TEST(CalibrateProcedure, MovementWhileMeasuringThrowsThePositionAway) {
    Brick brick;
    Procedure procedure(seed_options());
    pose_and_press_enter(procedure, brick, Face::PlusZ, 0);
    for (int i = 0; i < 20; ++i) procedure.feed(brick.read());
    ASSERT_EQ(procedure.phase(), Phase::Measuring);
    brick.pose(Face::PlusZ, 8);  // bumped
    const auto notices = hold_still(procedure, brick);
    ASSERT_TRUE(has(notices, Kind::Moved));
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
    EXPECT_EQ(procedure.step_index(), 0u);
    EXPECT_TRUE(procedure.samples().empty());
}

TEST(CalibrateProcedure, ASecondPositionThatWasNotTurnedIsCaught) {
    Brick brick;
    Procedure procedure(seed_options());
    ASSERT_TRUE(has(take_position(procedure, brick, Face::PlusZ, 0), Kind::Taken));
    const auto notices = take_position(procedure, brick, Face::PlusZ, 2);  // forgot to turn
    ASSERT_TRUE(has(notices, Kind::NotTurned)) << (notices.empty() ? "no notice" : notices.front().message);
    EXPECT_EQ(procedure.step_index(), 1u);
    EXPECT_TRUE(has(take_position(procedure, brick, Face::PlusZ, 180), Kind::Taken));
    EXPECT_EQ(procedure.step_index(), 2u);
}

TEST(CalibrateProcedure, TheSameFaceTwiceIsCaughtAndThatFaceStartsAgain) {
    Brick brick;
    Procedure procedure(seed_options());
    take_position(procedure, brick, Face::PlusZ, 0);
    take_position(procedure, brick, Face::PlusZ, 180);
    take_position(procedure, brick, Face::PlusZ, 90);  // asked for -z, put +z up again
    const auto notices = take_position(procedure, brick, Face::PlusZ, 270);
    ASSERT_TRUE(has(notices, Kind::SameFace));
    EXPECT_NE(notices.back().message.find("+z"), std::string::npos) << notices.back().message;
    EXPECT_EQ(procedure.step_index(), 2u);
    EXPECT_EQ(procedure.step().face, Face::MinusZ);
    EXPECT_EQ(procedure.samples().size(), 100u);
}

TEST(CalibrateProcedure, SaturatedReadingsAreNeverTaken) {
    Brick brick;
    Procedure procedure(seed_options());
    pose_and_press_enter(procedure, brick, Face::PlusZ, 0);
    procedure.feed(brick.read());
    procedure.feed({Eigen::Vector3d(-4096, 12, 40), true, std::nullopt});
    const auto notices = procedure.take_notices();
    ASSERT_TRUE(has(notices, Kind::Saturated));
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
    EXPECT_TRUE(procedure.samples().empty());
}

TEST(CalibrateProcedure, AWholeTurnEndsWhenCoverageReachesItsTarget) {
    Brick brick;
    Procedure procedure(turn_options());
    const auto notices = turn_face(procedure, brick, Face::PlusZ);
    ASSERT_TRUE(has(notices, Kind::Taken));
    const auto count = procedure.samples().size();
    EXPECT_GT(count, 330u) << "stopped before 95 % of the turn";
    EXPECT_LT(count, 370u) << "went on after the turn was complete";
    EXPECT_FALSE(procedure.samples().front().turn_deg.has_value());
}

TEST(CalibrateProcedure, ACompleteWholeTurnRunCoversEveryFace) {
    Brick brick;
    Procedure procedure(turn_options());
    for (Face face : kProcedureFaces) ASSERT_TRUE(has(turn_face(procedure, brick, face), Kind::Taken));
    EXPECT_EQ(procedure.phase(), Phase::Review);
}

TEST(CalibrateProcedure, TippingTheBrickDuringATurnIsCaught) {
    Brick brick;
    Procedure procedure(turn_options());
    pose_and_press_enter(procedure, brick, Face::PlusZ, 0);
    for (int deg = 0; deg < 90; ++deg) {
        brick.pose(Face::PlusZ, deg);
        procedure.feed(brick.read());
    }
    brick.pose(Face::PlusZ, 90, Eigen::Vector3d(0, 15, 0));
    procedure.feed(brick.read());
    EXPECT_TRUE(has(procedure.take_notices(), Kind::Tilted));
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
}

TEST(CalibrateProcedure, TheSameFaceTwiceIsCaughtInWholeTurnsToo) {
    Brick brick;
    Procedure procedure(turn_options());
    turn_face(procedure, brick, Face::PlusZ);
    EXPECT_TRUE(has(turn_face(procedure, brick, Face::PlusZ), Kind::SameFace));
    EXPECT_EQ(procedure.step_index(), 1u);
}

// The loop the issue found: a face put up a step early is taken for the face asked, and the
// later, correct step then "reads the same" however often it is done. b leads out.
TEST(CalibrateProcedure, AFaceMeasuredOnTheWrongStepCanBeRedoneFromTheStepItBlocks) {
    Brick brick;
    Procedure procedure(turn_options());
    ASSERT_NO_FATAL_FAILURE(take_turns(procedure, brick, {Face::PlusZ, Face::MinusZ, Face::MinusX}))
        << "asked +x, -x put up";
    for (int attempt = 0; attempt < 2; ++attempt) {
        const auto notices = turn_face(procedure, brick, Face::MinusX);  // asked -x: right, yet refused
        ASSERT_TRUE(has(notices, Kind::SameFace));
        EXPECT_NE(notices.back().message.find("press b to redo face +x"), std::string::npos)
            << notices.back().message;
        EXPECT_EQ(procedure.step().face, Face::MinusX);
    }
    procedure.press(Key::Back);
    const auto back = procedure.take_notices();
    ASSERT_TRUE(has(back, Kind::Back));
    EXPECT_EQ(back.back().message, "Back to face +x, to measure it again with +x up.");
    EXPECT_EQ(procedure.step().face, Face::PlusX);
    EXPECT_EQ(procedure.step_index(), 2u) << "the faces before +x are kept";
    ASSERT_NO_FATAL_FAILURE(take_turns(procedure, brick, {Face::PlusX, Face::MinusX}));
    EXPECT_EQ(procedure.step().face, Face::PlusY);
}

// b goes back to the suspect face only while the refusal stands: once a face is taken, b is
// the plain step back again.
TEST(CalibrateProcedure, BackAfterTheRefusedFaceIsTakenIsThePlainStepBack) {
    Brick brick;
    Procedure procedure(turn_options());
    turn_face(procedure, brick, Face::PlusZ);
    ASSERT_TRUE(has(turn_face(procedure, brick, Face::PlusZ), Kind::SameFace));
    ASSERT_TRUE(has(turn_face(procedure, brick, Face::MinusZ), Kind::Taken));
    procedure.press(Key::Back);
    EXPECT_EQ(procedure.step().face, Face::MinusZ) << "back to the start of the face just done";
    EXPECT_EQ(procedure.step_index(), 1u);
}

TEST(CalibrateProcedure, TheWrongFaceUpIsNamedFromTheAxisThatHeldSteady) {
    Brick brick;
    Procedure procedure(turn_options());
    ASSERT_NO_FATAL_FAILURE(take_turns(procedure, brick, {Face::PlusZ, Face::MinusZ}));
    const auto kept = procedure.samples().size();
    const auto notices = turn_face(procedure, brick, Face::PlusZ);  // asked +x, left on +z
    ASSERT_TRUE(has(notices, Kind::WrongFace)) << (notices.empty() ? "none" : notices.back().message);
    EXPECT_EQ(notices.back().message,
              "The z reading held steady while the brick turned, and x did not: +z (it reads as face +z did) "
              "is up, not +x. Put the brick down with +x up and press Enter to turn again.");
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
    EXPECT_EQ(procedure.step().face, Face::PlusX);
    EXPECT_EQ(procedure.samples().size(), kept) << "the faces done are kept, the wrong turn is not";
}

TEST(CalibrateProcedure, TheWrongFaceUpOnTheFirstStepIsNamedWithBothSigns) {
    Brick brick;
    Procedure procedure(turn_options());
    const auto notices = turn_face(procedure, brick, Face::MinusY);  // asked +z
    ASSERT_TRUE(has(notices, Kind::WrongFace)) << (notices.empty() ? "none" : notices.back().message);
    EXPECT_NE(notices.back().message.find("The y reading held steady while the brick turned, and z did not: "
                                          "±y is up, not +z."),
              std::string::npos)
        << notices.back().message;
    EXPECT_EQ(procedure.step_index(), 0u);
}

// Turned three times slower than the prompt asks (a minute a turn: 0.08 degrees a reading at
// 75 Hz), the wrong face is still named, not called a tip (a 2 s watch called it one), and
// "Nothing is turning" is not said while the readings move.
TEST(CalibrateProcedure, AWrongFaceTurnedSlowlyIsNamedNotCalledATip) {
    Brick brick;
    Procedure procedure(turn_options());
    const auto notices = turn_face(procedure, brick, Face::PlusX, 360.0 / (60 * 75));  // asked +z
    ASSERT_TRUE(has(notices, Kind::WrongFace)) << (notices.empty() ? "none" : notices.back().message);
    EXPECT_NE(notices.back().message.find("±x is up, not +z."), std::string::npos) << notices.back().message;
}

// Tipped at once, before the turn has moved the other axes: some other axis is still level,
// so the procedure watches a while for a wrong face, then says the brick tipped.
TEST(CalibrateProcedure, ATipBeforeTheTurnHasStartedIsCalledATipWithinTheWatch) {
    Brick brick;
    Procedure procedure(turn_options());
    pose_and_press_enter(procedure, brick, Face::PlusZ, 0);
    for (int i = 0; i < 20; ++i) procedure.feed(brick.read());  // the turn starts level
    brick.pose(Face::PlusZ, 0, Eigen::Vector3d(0, 15, 0));
    std::vector<Notice> notices;
    int readings = 0;
    while (!has(notices, Kind::Tilted) && readings < 1000) {  // "Nothing is turning" may come first
        procedure.feed(brick.read());
        ++readings;
        for (auto& n : procedure.take_notices()) notices.push_back(n);
    }
    ASSERT_TRUE(has(notices, Kind::Tilted)) << (notices.empty() ? "none" : notices.back().message);
    EXPECT_LE(readings, procedure.options().wrong_face_readings + 2);
    EXPECT_GE(readings, procedure.options().wrong_face_readings) << "called a tip before the watch ended";
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
}

TEST(CalibrateProcedure, RedoDropsTheMeasurementInProgressOrTheLastStep) {
    Brick brick;
    Procedure procedure(seed_options());
    procedure.press(Key::Redo);
    EXPECT_TRUE(has(procedure.take_notices(), Kind::Nothing));
    take_position(procedure, brick, Face::PlusZ, 0);
    ASSERT_EQ(procedure.step_index(), 1u);
    procedure.press(Key::Redo);  // waiting: redo the last taken step
    EXPECT_EQ(procedure.step_index(), 0u);
    EXPECT_TRUE(procedure.samples().empty());
    pose_and_press_enter(procedure, brick, Face::PlusZ, 0);
    procedure.feed(brick.read());
    ASSERT_EQ(procedure.phase(), Phase::Measuring);
    procedure.press(Key::Redo);  // measuring: restart this step
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
    EXPECT_EQ(procedure.step_index(), 0u);
}

TEST(CalibrateProcedure, BackGoesToThePreviousFaceAndDropsItsPositions) {
    Brick brick;
    Procedure procedure(seed_options());
    take_position(procedure, brick, Face::PlusZ, 0);
    take_position(procedure, brick, Face::PlusZ, 180);
    take_position(procedure, brick, Face::MinusZ, 0);
    ASSERT_EQ(procedure.step_index(), 3u);
    procedure.press(Key::Back);
    EXPECT_EQ(procedure.step_index(), 0u);
    EXPECT_EQ(procedure.step().face, Face::PlusZ);
    EXPECT_TRUE(procedure.samples().empty());
    procedure.press(Key::Back);
    EXPECT_TRUE(has(procedure.take_notices(), Kind::Nothing));
}

TEST(CalibrateProcedure, BackFromReviewReopensTheLastFace) {
    Brick brick;
    Procedure procedure(turn_options());
    for (Face face : kProcedureFaces) turn_face(procedure, brick, face);
    ASSERT_EQ(procedure.phase(), Phase::Review);
    procedure.press(Key::Back);
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
    EXPECT_EQ(procedure.step().face, Face::MinusY);
    EXPECT_EQ(procedure.step_index(), 5u);
}

TEST(CalibrateProcedure, QuitStopsEverything) {
    Brick brick;
    Procedure procedure(seed_options());
    take_position(procedure, brick, Face::PlusZ, 0);
    procedure.press(Key::Quit);
    EXPECT_EQ(procedure.phase(), Phase::Quit);
    procedure.press(Key::Take);
    procedure.feed(brick.read());
    EXPECT_EQ(procedure.phase(), Phase::Quit);
}

// The faces of `samples` in order of appearance, with how many readings each has.
std::vector<std::pair<Face, std::size_t>> face_counts(const Samples& samples) {
    std::vector<std::pair<Face, std::size_t>> out;
    for (const Sample& s : samples) {
        if (!s.face) continue;
        if (out.empty() || out.back().first != *s.face) out.emplace_back(*s.face, 0);
        ++out.back().second;
    }
    return out;
}

TEST(CalibrateProcedure, AtTheEndOnlyTheChosenFacesAreMeasuredAgainAndTheRestKept) {
    Brick brick;
    Procedure procedure(turn_options());
    ASSERT_NO_FATAL_FAILURE(take_turns(procedure, brick, {Face::PlusZ, Face::MinusZ, Face::PlusX, Face::MinusX,
                                                          Face::PlusY, Face::MinusY}));
    ASSERT_EQ(procedure.phase(), Phase::Review);
    const Samples before = procedure.samples();
    EXPECT_FALSE(procedure.redo_faces({})) << "no face named: nothing changes";

    ASSERT_TRUE(procedure.redo_faces({Face::PlusZ, Face::MinusZ}));
    EXPECT_TRUE(procedure.redoing_faces());
    EXPECT_EQ(procedure.step().face, Face::PlusZ);
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
    const auto told = procedure.take_notices();
    ASSERT_EQ(told.size(), 1u);
    EXPECT_EQ(told[0].message, "Redoing faces +z and -z; the other faces are kept.");
    procedure.press(Key::Back);  // b would throw the kept faces away: it is off
    ASSERT_EQ(procedure.take_notices().size(), 1u);
    EXPECT_EQ(procedure.step().face, Face::PlusZ);

    // Measured again, +z is not "the same face as +z": its old centre is gone.
    ASSERT_NO_FATAL_FAILURE(take_turns(procedure, brick, {Face::PlusZ}));
    EXPECT_EQ(procedure.step().face, Face::MinusZ) << "the next chosen face, not +x";
    ASSERT_NO_FATAL_FAILURE(take_turns(procedure, brick, {Face::MinusZ}));
    EXPECT_EQ(procedure.phase(), Phase::Review);
    EXPECT_FALSE(procedure.redoing_faces());

    const Samples after = procedure.samples();
    const auto faces_before = face_counts(before), faces_after = face_counts(after);
    ASSERT_EQ(faces_after.size(), 6u);
    for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(faces_after[i].first, kProcedureFaces[i]) << "in the steps' order";
    // The four kept faces are the very readings taken before.
    std::size_t kept_before = 0, kept_after = 0;
    for (std::size_t i = 0; i < before.size(); ++i)
        if (before[i].face != Face::PlusZ && before[i].face != Face::MinusZ) ++kept_before;
    for (const Sample& s : after)
        if (s.face != Face::PlusZ && s.face != Face::MinusZ) ++kept_after;
    EXPECT_EQ(kept_before, kept_after);
    EXPECT_EQ(after.back().raw, before.back().raw) << "-y's last reading, untouched";
    EXPECT_NE(after.front().raw, before.front().raw) << "+z measured anew";
}

TEST(CalibrateProcedure, ASeedFaceRedoneAtTheEndTakesBothItsPositionsAgain) {
    Brick brick;
    Procedure procedure(seed_options());
    for (const auto& step : std::vector<Step>(procedure.steps()))
        ASSERT_TRUE(has(take_position(procedure, brick, step.face, *step.turn_deg()), Kind::Taken));
    ASSERT_TRUE(procedure.redo_faces({Face::MinusX}));
    (void)procedure.take_notices();
    EXPECT_EQ(procedure.step().face, Face::MinusX);
    EXPECT_EQ(procedure.step().position, 0);
    // The second position is checked against this face's new first one, not the run's last.
    ASSERT_TRUE(has(take_position(procedure, brick, Face::MinusX, 0.0), Kind::Taken));
    const auto not_turned = take_position(procedure, brick, Face::MinusX, 0.0);
    EXPECT_TRUE(has(not_turned, Kind::NotTurned));
    ASSERT_TRUE(has(take_position(procedure, brick, Face::MinusX, 180.0), Kind::Taken));
    EXPECT_EQ(procedure.phase(), Phase::Review);
    EXPECT_EQ(procedure.samples().size(), 12u * 50u);
}

// The case: +y's second position turned 150 degrees, not 180. It is taken (the person
// may go on), with a warning that names the face and offers r; a true half turn is not warned.
TEST(CalibrateProcedure, ASeedPositionTurnedShortOfHalfATurnIsWarnedAtTheStep) {
    for (const double second_turn : {180.0, 150.0}) {
        Brick brick;
        Procedure procedure(seed_options());
        std::vector<Notice> warned;
        for (const auto& step : std::vector<Step>(procedure.steps())) {
            const bool short_turn = step.face == Face::PlusY && step.position == 1;
            const auto notices = take_position(procedure, brick, step.face, short_turn ? second_turn : *step.turn_deg());
            ASSERT_TRUE(has(notices, Kind::Taken)) << face_name(step.face);
            for (const Notice& n : notices)
                if (n.kind == Kind::ShortTurn) warned.push_back(n);
            for (const Notice& n : procedure.take_notices())
                if (n.kind == Kind::ShortTurn) warned.push_back(n);
            if (short_turn && second_turn != 180.0) {
                ASSERT_EQ(warned.size(), 1u) << "warned at the step itself";
                EXPECT_THAT(warned[0].message, ::testing::HasSubstr("The two positions of face +y look less than half "
                                                                    "a turn apart"));
                EXPECT_THAT(warned[0].message, ::testing::HasSubstr("Press r to take the second position again"));
                // r takes it again: the step before is dropped, and a true half turn is not warned.
                procedure.press(Key::Redo);
                (void)procedure.take_notices();
                EXPECT_EQ(procedure.step().face, Face::PlusY);
                EXPECT_EQ(procedure.step().position, 1);
                const auto again = take_position(procedure, brick, Face::PlusY, 180.0);
                ASSERT_TRUE(has(again, Kind::Taken));
                EXPECT_FALSE(has(again, Kind::ShortTurn));
                warned.clear();
            }
        }
        EXPECT_TRUE(warned.empty()) << second_turn << ": " << (warned.empty() ? "" : warned[0].message);
        EXPECT_EQ(procedure.phase(), Phase::Review);
    }
}

}  // namespace
}  // namespace magcald::cli
