// What `magcald calibrate` and the other subcommands tell a person, checked on the real binary
// (issue #24, items 5 to 8): paths refused before the first step and the rescue's advice,
// text at narrow terminal widths (help, verdict, the live status line), and command-line
// errors.
#include "calibrate_pty.hpp"
#include "cli_fixture.hpp"
#include "cli_process.hpp"

#include "magcald/core/text.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/files.hpp"
#include "test_paths.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <grp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string_view>

// The tests are compiled as unity units: the helpers keep to a namespace of their own.
namespace magcald::test::calibrate_text {
namespace {

using namespace std::chrono_literals;

// The subcommands `magcald --help` lists.
std::vector<std::string> subcommands() {
    const ProcessResult top = run_magcald({"--help"});
    std::vector<std::string> names;
    bool listed = false;
    for (const std::string& line : lines_of(top.out)) {
        if (line.starts_with("Subcommands:")) {
            listed = true;
        } else if (listed && line.starts_with("  ") && line.size() > 2 && line[2] != ' ') {
            names.push_back(line.substr(2, line.find(' ', 2) - 2));
        }
    }
    return names;
}

// The options of `command` that take a number, as its --help shows them ("--samples N",
// "--noise NUMBER").
std::vector<std::string> numeric_options(const std::string& command) {
    static const std::regex kNumberOption(R"(^\s+(?:-\w,)?(--[a-z0-9-]+) (N|NUMBER)\b.*)");
    std::vector<std::string> options;
    std::smatch match;
    for (const std::string& line : lines_of(run_magcald({command, "--help"}).out))
        if (std::regex_match(line, match, kNumberOption)) options.push_back(match[1]);
    return options;
}

// A usage error as every subcommand tells it: its name first, the way to its help last.
void expect_usage_error(const ProcessResult& r, const std::string& command, const std::string& first_line_start) {
    EXPECT_EQ(r.exit_code, kUsageError) << r.err;
    const std::vector<std::string> lines = lines_of(r.err);
    ASSERT_EQ(lines.size(), 2u) << r.err;
    EXPECT_TRUE(lines[0].starts_with(first_line_start)) << "wanted: " << first_line_start << "...\ngot: " << lines[0];
    EXPECT_EQ(lines[1], "Run 'magcald " + command + " --help' for its options.");
}

// How a terminal wraps a line that fills its last column: xterm's way (the cursor waits there
// until the next character comes), or at once (terminals without xterm's "xenl").
enum class LineWrap { Deferred, Immediate };

// A terminal of `columns` columns, as far as magcald draws on one: text with the terminal's own
// line wrap, carriage return, line feed, erase to the end of the line (ESC [ K) and cursor up
// (ESC [ A). Its rows are what a person sees, scrollback included.
class TerminalModel {
public:
    TerminalModel(std::size_t columns, LineWrap wrap) : columns_(columns), wrap_(wrap) {}

    void feed(std::string_view raw) {
        for (std::size_t i = 0; i < raw.size(); ++i) {
            const char c = raw[i];
            if (c == '\x1b' && i + 1 < raw.size() && raw[i + 1] == '[') {
                std::size_t end = i + 2;
                while (end < raw.size() && !std::isalpha(static_cast<unsigned char>(raw[end]))) ++end;
                if (end == raw.size()) return;
                control(raw[end], raw.substr(i + 2, end - i - 2));
                i = end;
            } else if (c == '\r') {
                column_ = 0;
                wrap_pending_ = false;
            } else if (c == '\n') {
                ++row_;
                wrap_pending_ = false;
            } else if ((static_cast<unsigned char>(c) & 0xC0) == 0x80) {
                if (!last_cell_.empty()) cell(last_row_, last_column_) += c;  // the rest of a UTF-8 character
            } else if (static_cast<unsigned char>(c) >= 0x20) {
                put(c);
            }
        }
    }

    std::vector<std::string> rows() const {
        std::vector<std::string> out;
        for (const auto& cells : cells_) {
            std::string row;
            for (const std::string& one : cells) row += one.empty() ? " " : one;
            out.push_back(row.substr(0, row.find_last_not_of(' ') + 1));
        }
        return out;
    }

private:
    void control(char final, std::string_view parameters) {
        wrap_pending_ = false;
        if (final == 'K') {
            auto& cells = line(row_);
            if (cells.size() > column_) cells.resize(column_);
        } else if (final == 'A') {
            const std::size_t up = parameters.empty() ? 1 : std::stoul(std::string(parameters));
            row_ -= std::min(row_, up);
        }
    }
    void put(char c) {
        if (wrap_pending_) {
            ++row_;
            column_ = 0;
            wrap_pending_ = false;
        }
        cell(row_, column_) = std::string(1, c);
        last_row_ = row_;
        last_column_ = column_;
        last_cell_ = "set";
        if (column_ + 1 < columns_) {
            ++column_;
        } else if (wrap_ == LineWrap::Deferred) {
            wrap_pending_ = true;
        } else {
            ++row_;
            column_ = 0;
        }
    }
    std::vector<std::string>& line(std::size_t row) {
        if (cells_.size() <= row) cells_.resize(row + 1);
        return cells_[row];
    }
    std::string& cell(std::size_t row, std::size_t column) {
        auto& cells = line(row);
        if (cells.size() <= column) cells.resize(column + 1);
        return cells[column];
    }

    std::size_t columns_;
    LineWrap wrap_;
    std::vector<std::vector<std::string>> cells_;
    std::size_t row_ = 0, column_ = 0;
    bool wrap_pending_ = false;
    std::size_t last_row_ = 0, last_column_ = 0;
    std::string last_cell_;
};

// Whether a row shows a piece of the live status: a reading's "X  1234", still / moving, a bar
// and its share, the free rotation's sphere map and its counts.
bool shows_status(const std::string& row) {
    static const std::regex kStatusPiece(
        R"((^|\s)[XYZ] +-?\d+(\s|$)|turn covered|sphere covered|- press Enter|no reading yet|\[[#.]{3,}|)"
        R"(readings, \d+ rejected|fit: |^\s*(up|down)?\s*[#.]( [#.])*\s*$|^\s*(moving|still|-?\d+ %|%)\s*$)");
    return std::regex_search(row, kStatusPiece);
}

// The raw output cut after each clearing of the status ("\r ESC[K", then "ESC[A ESC[K" for each
// line above): the places where no piece of the status may be left on the screen.
std::vector<std::size_t> ends_of_status_clears(const std::string& raw) {
    static const std::string kClear = "\r\x1b[K", kLineUp = "\x1b[A\x1b[K";
    std::vector<std::size_t> ends;
    for (std::size_t at = raw.find(kClear); at != std::string::npos; at = raw.find(kClear, at)) {
        at += kClear.size();
        while (raw.compare(at, kLineUp.size(), kLineUp) == 0) at += kLineUp.size();
        ends.push_back(at);
    }
    return ends;
}

// The lines the program drew after an erase (ESC[K), up to the next line end: each a line it
// wrapped itself.
std::vector<std::string> lines_drawn_after_erases(const std::string& raw) {
    std::vector<std::string> lines;
    for (std::size_t at = raw.find("\x1b[K"); at != std::string::npos; at = raw.find("\x1b[K", at)) {
        at += 3;
        lines.push_back(raw.substr(at, raw.find_first_of("\r\n\x1b", at) - at));
    }
    return lines;
}

// Each redraw of the status cleared every line it drew before, on either kind of terminal, and
// drew no line the terminal would wrap itself (none reaches the last column) nor a share cut
// from its number.
void expect_every_redraw_cleared(const std::string& raw, std::size_t columns) {
    const std::vector<std::size_t> clears = ends_of_status_clears(raw);
    ASSERT_GE(clears.size(), 5u);
    for (const LineWrap wrap : {LineWrap::Deferred, LineWrap::Immediate}) {
        for (const std::size_t end : clears) {
            TerminalModel terminal(columns, wrap);
            terminal.feed(std::string_view(raw).substr(0, end));
            for (const std::string& row : terminal.rows())
                ASSERT_FALSE(shows_status(row))
                    << (wrap == LineWrap::Deferred ? "xterm" : "immediate wrap") << ": left on the screen after a "
                    << "redraw: '" << row << "'\n" << fmt::format("{}", fmt::join(terminal.rows(), "\n"));
        }
    }
    for (const std::string& line : lines_drawn_after_erases(raw)) {
        if (!shows_status(line)) continue;  // a message after the status: wrapped as text is
        EXPECT_LT(text_columns(line), columns) << "the terminal would wrap it itself: '" << line << "'";
        const std::size_t first = line.find_first_not_of(' ');
        EXPECT_FALSE(first != std::string::npos && line[first] == '%') << "a share cut from its number: '" << line << "'";
    }
}

class CalibrateTextPty : public CalibrateOnSimTest {
protected:
    CalibrateTextPty() : CalibrateOnSimTest(30) {}
    std::vector<std::string> env() const {
        return {"MAGCALD_SIM_CONTROL=" + control_, "MAGCALD_SIM_SEED=5", "TERM=dumb", "MAGCALD_SIM_SPEED=10"};
    }
};

// Item 7: at 60 columns the live status line wrapped ("92 / %") and a redraw left a stale half
// line. Every redraw now clears all it drew, and no share is cut from its "%".
TEST_F(CalibrateTextPty, AtSixtyColumnsEachStatusRedrawClearsAllItDrew) {
    constexpr std::size_t kColumns = 60;
    PtySession pty(args("six-face"), env(), kColumns);
    ASSERT_TRUE(pty.wait_for("Step 1 of 6")) << screen_text(pty.output());
    hands("face +z 0");
    ASSERT_TRUE(pty.wait_for("- press Enter")) << screen_text(pty.output());
    pty.send("\r");
    hands("spin 30");
    for (int redraw = 0; redraw < 5; ++redraw)
        ASSERT_TRUE(pty.wait_for("turn covered")) << screen_text(pty.output());
    pty.send("q");  // no step done yet: q quits at once
    ASSERT_TRUE(pty.wait_for("Nothing was written")) << screen_text(pty.output());
    EXPECT_EQ(pty.wait_exit(), 2);

    expect_every_redraw_cleared(pty.output(), kColumns);
}

// The free rotation's status: the sphere map above the line, redrawn as a block.
TEST_F(CalibrateTextPty, AtSixtyColumnsEachSphereMapRedrawClearsAllItDrew) {
    constexpr std::size_t kColumns = 60;
    PtySession pty(args("ellipsoid"), env(), kColumns);
    ASSERT_TRUE(pty.wait_for("free rotation")) << screen_text(pty.output());
    pty.send("\r");
    for (const std::string& line : scripted_orientations(5, 24)) {
        hands(line);
        ASSERT_TRUE(pty.wait_for("sphere covered")) << screen_text(pty.output());
    }
    pty.send("q");
    ASSERT_TRUE(pty.wait_for("Nothing was written")) << screen_text(pty.output());
    EXPECT_EQ(pty.wait_exit(), 2);
    expect_every_redraw_cleared(pty.output(), kColumns);
}
// The words of a text whatever its line breaks, a list's items apart ("a,b" -> "a," "b"): where
// a line may end. A word cut anywhere else ("hyb" / "rid") makes other words.
std::vector<std::string> words_of_lines(const std::string& text) {
    std::string joined = text;
    std::replace(joined.begin(), joined.end(), '\n', ' ');
    std::vector<std::string> words;
    for (std::string_view word : split_whitespace(joined)) {
        for (std::size_t start = 0; start < word.size();) {
            const std::size_t end = std::min(word.find(',', start), word.size() - 1) + 1;
            words.emplace_back(word.substr(start, end - start));
            start = end;
        }
    }
    return words;
}

// What `magcald ARGS` shows on a terminal `columns` wide, as its lines.
std::string shown_on_a_terminal(const std::vector<std::string>& args, unsigned short columns) {
    PtySession pty(args, {}, columns);
    EXPECT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());
    return screen_text(pty.output());
}

// The test process's working directory for a while: a program started meanwhile inherits it.
class WorkingDirectory {
public:
    explicit WorkingDirectory(const std::filesystem::path& dir) : saved_(std::filesystem::current_path()) {
        std::filesystem::current_path(dir);
    }
    ~WorkingDirectory() { std::filesystem::current_path(saved_); }
    WorkingDirectory(const WorkingDirectory&) = delete;
    WorkingDirectory& operator=(const WorkingDirectory&) = delete;

private:
    std::filesystem::path saved_;
};

// The calibration a failed save kept, as the message names it ("... is kept in PATH; ...").
std::string kept_path_in(const std::string& message) {
    std::smatch match;
    return std::regex_search(message, match, std::regex(R"(The new calibration is kept in (\S+);)")) ? match[1].str()
                                                                                                      : std::string();
}

// Runs `magcald ARGS` as the user nobody, in `dir` (which nobody may write), and returns what it
// printed (stdout and stderr together) and its exit code. A run that hangs ends after a minute.
ProcessResult run_as_nobody(const std::vector<std::string>& args, const std::filesystem::path& dir) {
    constexpr uid_t kNobody = 65534;
    const std::string log = (dir / "output.txt").string();
    std::vector<std::string> argv_strings{magcald::test_paths::magcald_binary()};
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& arg : argv_strings) argv.push_back(arg.data());
    argv.push_back(nullptr);
    const pid_t child = ::fork();
    if (child == 0) {
        const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int in = ::open("/dev/null", O_RDONLY);
        if (out < 0 || in < 0 || ::dup2(out, 1) < 0 || ::dup2(out, 2) < 0 || ::dup2(in, 0) < 0) ::_exit(126);
        if (::chdir(dir.c_str()) != 0 || ::setgroups(0, nullptr) != 0 || ::setgid(kNobody) != 0 ||
            ::setuid(kNobody) != 0)
            ::_exit(126);
        ::alarm(60);
        ::setenv("MAGCALD_SIM_SPEED", "10", 1);
        ::execv(argv[0], argv.data());
        ::_exit(127);
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    ProcessResult result;
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.err = io::read_file(log);
    return result;
}

// Item 5: --output /proc/x was not refused up front (a missing folder was): it failed after the
// whole run. A folder that cannot take a new file is found before the first step, for --record
// and --plot too, with advice that can work (no sudo: root cannot write there either).
TEST_F(CalibrateTextPty, AnOutputRecordOrPlotWhereNoFileCanBeMadeIsRefusedBeforeTheFirstStep) {
    const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
        {{"--output", "/proc/magcald-test.conf"},
         "cannot save to /proc/magcald-test.conf: the folder /proc cannot hold a new file (No such file or "
         "directory); choose another --output"},
        {{"--record", "/proc/magcald-test.csv"},
         "cannot write to /proc/magcald-test.csv: the folder /proc cannot hold a new file (No such file or "
         "directory); choose another --record"},
        {{"--plot", "/proc/magcald-test.svg"},
         "cannot write to /proc/magcald-test.svg: the folder /proc cannot hold a new file (No such file or "
         "directory); choose another --plot"},
        {{"--plot", path("no-such-folder/run.svg")},
         "cannot write to " + path("no-such-folder/run.svg") + ": the folder " + path("no-such-folder") +
             " does not exist; choose another --plot"},
    };
    for (const auto& [extra, message] : cases) {
        SCOPED_TRACE(extra[0] + " " + extra[1]);
        std::vector<std::string> command = args("six-face");
        if (extra[0] == "--output") {
            *(std::find(command.begin(), command.end(), "--output") + 1) = extra[1];
        } else {
            command.insert(command.end(), extra.begin(), extra.end());
        }
        PtySession pty(command, env());
        EXPECT_EQ(pty.wait_exit(), 1) << screen_text(pty.output());
        EXPECT_NE(screen_text(pty.output()).find("magcald: " + message + "\n"), std::string::npos)
            << screen_text(pty.output());
        EXPECT_EQ(pty.output().find("Step 1"), std::string::npos) << "refused before any work";
        EXPECT_EQ(pty.output().find("sudo"), std::string::npos);
    }
}

// Item 5: a save that fails after the run keeps the calibration, named by a clean absolute path
// (it was "/tmp/ux/./magcald-..."), with no sudo cp that could not work: the folder is gone.
TEST_F(CalibrateTextPty, AResultThatCannotBeSavedIsKeptUnderACleanPathWithAdviceThatCanWork) {
    std::filesystem::create_directory(path("out"));
    std::filesystem::create_directory(path("here"));
    std::vector<std::string> command = args("seed", {"--yes"}, /*samples=*/20);
    *(std::find(command.begin(), command.end(), "--output") + 1) = path("out/cal.conf");
    const WorkingDirectory here(path("here"));
    PtySession pty(command, env());
    ASSERT_TRUE(pty.wait_for("Face calibration, the paper's method")) << screen_text(pty.output());
    std::filesystem::remove_all(path("out"));  // after the check before the first step
    EXPECT_EQ(pty.wait_exit(), 1) << screen_text(pty.output());
    const std::string screen = screen_text(pty.output());
    EXPECT_NE(screen.find("magcald: could not save to " + path("out/cal.conf") + ": "), std::string::npos) << screen;
    const std::string kept = kept_path_in(screen);
    ASSERT_FALSE(kept.empty()) << screen;
    EXPECT_EQ(std::filesystem::path(kept).parent_path(), std::filesystem::weakly_canonical(path("here")));
    EXPECT_EQ(kept.find("/./"), std::string::npos) << kept;
    EXPECT_EQ(io::load_calibration(kept).method, CalibrationMethod::Seed);
    EXPECT_NE(screen.find("; " + path("out/cal.conf") + " cannot hold the file: choose another --output"),
              std::string::npos)
        << screen;
    EXPECT_EQ(screen.find("sudo"), std::string::npos) << screen;
}

// Item 5: where only a permission stands in the way, the advice is root's: refused up front,
// and a save refused at the end (the folder's sticky bit keeps root's file) says sudo cp.
TEST_F(CalibrateTextPty, AsAUserWithoutPermissionTheAdviceIsToRunAsRootOrSudoCp) {
    if (::geteuid() != 0) GTEST_FAIL() << "needs root to run magcald as nobody (the suite runs as root in CI)";
    std::filesystem::permissions(dir_, std::filesystem::perms(0755));
    const std::filesystem::path here = path("here");
    std::filesystem::create_directory(here);
    std::filesystem::permissions(here, std::filesystem::perms(0777));
    const auto command = [&](const std::string& output) {
        return std::vector<std::string>{"calibrate", "--yes", "--device", "sim", "--method", "seed", "--samples",
                                        "10", "--output", output, "--bus", "unix:path=" + path("no-bus")};
    };
    std::filesystem::create_directory(path("locked"));  // root's, 0755
    const ProcessResult refused = run_as_nobody(command(path("locked/cal.conf")), here);
    EXPECT_EQ(refused.exit_code, 1) << refused.err;
    EXPECT_NE(refused.err.find("magcald: cannot save to " + path("locked/cal.conf") + ": no permission to create a "
                               "file in " + path("locked") + " (run as root, or choose another --output)"),
              std::string::npos)
        << refused.err;
    EXPECT_EQ(refused.err.find("Step 1"), std::string::npos) << refused.err;

    // Anyone may add a file to a sticky folder, but only root may replace root's file there.
    std::filesystem::create_directory(path("shared"));
    std::filesystem::permissions(path("shared"), std::filesystem::perms(01777));
    write("shared/cal.conf", "# root's calibration\n");
    const ProcessResult kept = run_as_nobody(command(path("shared/cal.conf")), here);
    EXPECT_EQ(kept.exit_code, 1) << kept.err;
    const std::string kept_path = kept_path_in(kept.err);
    ASSERT_FALSE(kept_path.empty()) << kept.err;
    EXPECT_EQ(std::filesystem::path(kept_path).parent_path(), std::filesystem::weakly_canonical(here));
    EXPECT_NE(kept.err.find("; install it with: sudo cp " + kept_path + " " + path("shared/cal.conf") + "\n"),
              std::string::npos)
        << kept.err;
    EXPECT_EQ(io::read_file(path("shared/cal.conf")), "# root's calibration\n");
}

// Item 7: the help pages ran past 100 columns and the terminal broke their words ("default hyb"
// / "rid"). Every page is wrapped to the terminal at spaces: no line wider, no word cut (the
// same words as unwrapped).
void expect_every_help_page_fits(unsigned short columns) {
    std::vector<std::vector<std::string>> pages{{"--help"}};
    for (const std::string& command : subcommands()) pages.push_back({command, "--help"});
    ASSERT_GE(pages.size(), 8u);
    for (const auto& page : pages) {
        const std::vector<std::string> words = words_of_lines(run_magcald(page).out);
        ASSERT_GT(words.size(), 10u) << page[0];
        SCOPED_TRACE(fmt::format("magcald {} at {} columns", fmt::join(page, " "), columns));
        const std::string shown = shown_on_a_terminal(page, columns);
        for (const std::string& line : lines_of(shown))
            EXPECT_LE(text_columns(line), columns) << "wider than the terminal: '" << line << "'";
        EXPECT_EQ(words_of_lines(shown), words) << shown;
    }
}

// Two cases, one a width: each runs the binary on every page twice (plain and on a pty).
TEST(CalibrateTextHelp, EveryHelpPageFitsAHundredColumnsAndKeepsItsWordsWhole) { expect_every_help_page_fits(100); }

TEST(CalibrateTextHelp, EveryHelpPageFitsTheTerminalAndKeepsItsWordsWhole) {
    expect_every_help_page_fits(60);
    // The descriptions keep to their column: "--samples N" and its words beside it, wrapped under them.
    const std::vector<std::string> lines = lines_of(shown_on_a_terminal({"calibrate", "--help"}, 60));
    const auto samples = std::find_if(lines.begin(), lines.end(), [](const std::string& l) { return l.starts_with("  --samples N "); });
    ASSERT_NE(samples, lines.end());
    EXPECT_EQ(samples->find("readings averaged"), 30u) << *samples;
    EXPECT_EQ((samples + 1)->find_first_not_of(' '), 30u) << *(samples + 1);
}

// Item 7: at 60 columns the verdict's aligned labels collapsed ("Field: 48.50 uT"). A label keeps
// its values' column, and what does not fit goes on under the value.
TEST_F(CalibrateTextPty, AtSixtyColumnsTheVerdictKeepsItsLabelsAndValuesApart) {
    constexpr std::size_t kColumns = 60;
    PtySession pty(args("seed", {"--yes"}, /*samples=*/10), env(), kColumns);
    ASSERT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());
    const std::vector<std::string> lines = lines_of(screen_text(pty.output()));
    for (const std::string& line : lines) EXPECT_LE(text_columns(line), kColumns) << "'" << line << "'";
    constexpr std::size_t kValueColumn = 15;  // "Field spread:  "
    int labels = 0;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        for (const std::string label : {"Offset (uT):", "Field:", "Field spread:", "Heading:", "Verdict:"}) {
            if (!lines[i].starts_with(label + " ")) continue;
            ++labels;
            EXPECT_EQ(lines[i].find_first_not_of(' ', label.size()), kValueColumn) << "'" << lines[i] << "'";
            // Its continuation lines (indented further than a reason's two spaces) start under the value.
            for (std::size_t next = i + 1; next < lines.size() && lines[next].starts_with("   "); ++next)
                EXPECT_EQ(lines[next].find_first_not_of(' '), kValueColumn) << "'" << lines[next] << "'";
        }
    }
    EXPECT_EQ(labels, 5) << screen_text(pty.output());
}

// Item 7: "The 0 steps done so far are kept." The lost sensor's pause says what is kept as a
// person would; the whole turn's prompt says to press Enter and then turn the brick by hand.
TEST_F(CalibrateTextPty, ThePauseSaysWhatIsKeptInWords) {
    PtySession pty(args("seed"), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 12")) << screen_text(pty.output());
    hands("unplug");
    ASSERT_TRUE(pty.wait_for("Enter tries again; q quits. No step is done yet.\r\n")) << screen_text(pty.output());
    hands("replug");
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("The sensor answers again")) << screen_text(pty.output());
    hands("face +z 0");
    ASSERT_TRUE(pty.wait_for("- press Enter")) << screen_text(pty.output());
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("Face +z, position 0 taken.")) << screen_text(pty.output());
    hands("unplug");
    ASSERT_TRUE(pty.wait_for("Enter tries again; q quits. The step done so far is kept.\r\n"))
        << screen_text(pty.output());
    pty.send("q");
    EXPECT_EQ(pty.wait_exit(), 2) << screen_text(pty.output());
    EXPECT_EQ(pty.output().find("0 steps"), std::string::npos);
}

TEST_F(CalibrateTextPty, TheWholeTurnsPromptSaysToPressEnterThenTurnTheBrickByHand) {
    PtySession pty(args("six-face"), env());
    ASSERT_TRUE(pty.wait_for("Put the brick flat with +Z up and press Enter. Then turn it slowly by hand, one whole "
                             "turn, keeping it flat on the table with +Z up (about 20 seconds); it ends by itself "
                             "when the turn is covered."))
        << screen_text(pty.output());
    EXPECT_EQ(pty.output().find("hands off"), std::string::npos);
    pty.send("q");
    EXPECT_EQ(pty.wait_exit(), 2) << screen_text(pty.output());
}

// Item 8: "--samples abc" said "Value abc not in range 10 to 100000" without the subcommand.
// One case a subcommand, so ctest runs them side by side (each runs the binary three times an
// option); the list is the binary's own, checked below.
const std::vector<std::string> kSubcommands{"fit",       "apply", "read",   "selftest", "run",
                                            "introspect", "calibrate", "field", "status", "watch"};

TEST(CalibrateTextOptions, TheSubcommandsCheckedAreTheBinarysOwn) { EXPECT_EQ(subcommands(), kSubcommands); }

class NumericOptions : public ::testing::TestWithParam<std::string> {};

TEST_P(NumericOptions, EachSaysWhatIsWrongWithItsValue) {
    const std::string& command = GetParam();
    for (const std::string& option : numeric_options(command)) {
        SCOPED_TRACE(command + " " + option);
        const std::string named = "magcald " + command + ": " + option;
        expect_usage_error(run_magcald({command, option, "abc"}), command, named + ": abc is not a number");
        const ProcessResult far = run_magcald({command, option, "-99999999"});
        expect_usage_error(far, command, named + ": -99999999 ");
        EXPECT_EQ(far.err.find("not a number"), std::string::npos) << far.err;
        expect_usage_error(run_magcald({command, option}), command, named + " needs a value");
    }
}

INSTANTIATE_TEST_SUITE_P(EverySubcommand, NumericOptions, ::testing::ValuesIn(kSubcommands),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

TEST(CalibrateTextOptions, TheSubcommandsWithNumbersHaveTenNumericOptionsBetweenThem) {
    std::size_t options = 0;
    for (const std::string& command : kSubcommands) options += numeric_options(command).size();
    EXPECT_GE(options, 10u) << "calibrate, read, fit, field and selftest have numbers to give";
}

TEST(CalibrateTextOptions, TheSampleCountIsANumberInItsRangeAndTheMethodOneOfTheMethods) {
    const auto samples = [](const std::string& value) { return run_magcald({"calibrate", "--samples", value}); };
    expect_usage_error(samples("abc"), "calibrate",
                       "magcald calibrate: --samples: abc is not a number (a whole number from 10 to 100000)");
    expect_usage_error(samples("5"), "calibrate",
                       "magcald calibrate: --samples: 5 is out of range (a whole number from 10 to 100000)");
    expect_usage_error(samples("12.5"), "calibrate", "magcald calibrate: --samples: 12.5 is not a whole number");
    expect_usage_error(run_magcald({"calibrate", "--method", "magneto"}), "calibrate",
                       "magcald calibrate: --method: magneto not in {seed,six-face,ellipsoid,hybrid,gravity,auto}");
    expect_usage_error(run_magcald({"fit", "--method", "seed"}), "fit", "magcald fit: --input is required");
    expect_usage_error(run_magcald({"selftest", "--address", "0x80"}), "selftest",
                       "magcald selftest: --address: 0x80 is out of range (a 7-bit address from 0x08 to 0x77)");
}

}  // namespace
}  // namespace magcald::test::calibrate_text
