#include "magcald/core/calibration_file.hpp"
#include "magcald/core/error.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/files.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <functional>
#include <fstream>
#include <future>

namespace magcald::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class FilesTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string pattern = (fs::temp_directory_path() / "magcald-files-XXXXXX").string();
        ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
        dir_ = pattern;
    }
    void TearDown() override {
        fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add);
        fs::remove_all(dir_);
    }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::vector<std::string> entries() const {
        std::vector<std::string> names;
        for (const auto& entry : fs::directory_iterator(dir_)) names.push_back(entry.path().filename().string());
        std::sort(names.begin(), names.end());
        return names;
    }
    static unsigned mode_of(const std::string& p) {
        struct stat info {};
        EXPECT_EQ(::stat(p.c_str(), &info), 0);
        return info.st_mode & 07777;
    }

    fs::path dir_;
};

std::string error_of(const std::function<void()>& action) {
    try {
        action();
    } catch (const Error& e) {
        return e.what();
    }
    ADD_FAILURE() << "no magcald::Error";
    return {};
}

TEST_F(FilesTest, WritesNewFileWithModeAndNoTempLeft) {
    write_file_atomically(path("a.conf"), "hello\n", 0600);
    EXPECT_EQ(read_file(path("a.conf")), "hello\n");
    EXPECT_EQ(mode_of(path("a.conf")), 0600u);
    EXPECT_EQ(entries(), std::vector<std::string>{"a.conf"});
}

TEST_F(FilesTest, ReplacesContentCompletely) {
    write_file_atomically(path("a.conf"), std::string(10000, 'x'));
    write_file_atomically(path("a.conf"), "short");
    EXPECT_EQ(read_file(path("a.conf")), "short");
    EXPECT_EQ(mode_of(path("a.conf")), 0644u);
    EXPECT_EQ(entries(), std::vector<std::string>{"a.conf"});
}

TEST_F(FilesTest, ReadsLargeAndEmptyFiles) {
    std::string big(300000, '\0');
    for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i % 251);
    write_file_atomically(path("big"), big);
    EXPECT_EQ(read_file(path("big")), big);
    write_file_atomically(path("empty"), "");
    EXPECT_EQ(read_file(path("empty")), "");
}

TEST_F(FilesTest, ReadOfMissingFileNamesPathAndReason) {
    const std::string message = error_of([&] { read_file(path("missing.conf")); });
    EXPECT_THAT(message, HasSubstr(path("missing.conf")));
    EXPECT_THAT(message, HasSubstr("No such file or directory"));
}

// Tries to replace `path` in a directory the caller cannot write to, from a child process
// (root writes anywhere, so a root test run drops to "nobody" in the child). Returns the
// child's exit status: 0 when write_file_atomically threw an Error naming the path and reason.
int replace_without_write_permission(const std::string& path, const fs::path& dir) {
    const pid_t child = ::fork();
    if (child == 0) {
        if (::geteuid() == 0) {
            if (::setresgid(65534, 65534, 65534) != 0 || ::setresuid(65534, 65534, 65534) != 0) ::_exit(3);
        } else {
            fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
        }
        try {
            write_file_atomically(path, "new");
        } catch (const Error& e) {
            const std::string message = e.what();
            const bool clear = message.find(path) != std::string::npos &&
                               message.find("Permission denied") != std::string::npos;
            ::_exit(clear ? 0 : 2);
        }
        ::_exit(1);  // the write went through
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST_F(FilesTest, FailureInUnwritableDirectoryLeavesOldFileIntact) {
    write_file_atomically(path("a.conf"), "old");
    fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                              fs::perms::others_read | fs::perms::others_exec);
    EXPECT_EQ(replace_without_write_permission(path("a.conf"), dir_), 0);
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add);
    EXPECT_EQ(read_file(path("a.conf")), "old");
    EXPECT_EQ(entries(), std::vector<std::string>{"a.conf"});
}

TEST_F(FilesTest, FailedWriteRemovesTheTempFileAndKeepsTheOldFile) {
    // A file-size limit makes write() itself fail (EFBIG) half-way, for root as well.
    write_file_atomically(path("a.conf"), "old");
    struct rlimit saved {};
    ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
    const auto previous_handler = std::signal(SIGXFSZ, SIG_IGN);
    struct rlimit small = saved;
    small.rlim_cur = 1024;
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    const std::string message = error_of([&] { write_file_atomically(path("a.conf"), std::string(4096, 'n')); });
    ::setrlimit(RLIMIT_FSIZE, &saved);
    std::signal(SIGXFSZ, previous_handler);
    EXPECT_THAT(message, HasSubstr("cannot write " + path(".a.conf.")));
    EXPECT_THAT(message, HasSubstr("File too large"));
    EXPECT_EQ(read_file(path("a.conf")), "old");
    EXPECT_EQ(entries(), std::vector<std::string>{"a.conf"});
}

TEST_F(FilesTest, ADirectoryTargetIsRefusedBeforeAnyTempFile) {
    fs::create_directory(path("target"));
    std::ofstream(path("target/inside")) << "x";
    const std::string message = error_of([&] { write_file_atomically(path("target"), "new"); });
    EXPECT_THAT(message, HasSubstr("cannot write " + path("target") + ": it is not a regular file"));
    EXPECT_EQ(entries(), std::vector<std::string>{"target"});
    EXPECT_TRUE(fs::exists(path("target/inside")));
}

TEST_F(FilesTest, MissingDirectoryIsNamed) {
    const std::string message = error_of([&] { write_file_atomically(path("no/such/dir/a.conf"), "x"); });
    EXPECT_THAT(message, HasSubstr(path("no/such/dir/a.conf")));
    EXPECT_THAT(message, HasSubstr("No such file or directory"));
}

Calibration sample_calibration(double offset_x) {
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;
    cal.offset_ut = Eigen::Vector3d(offset_x, -2, 3);
    cal.date = "2026-12-13T16:00:00Z";
    return cal;
}

// An atomic replace would turn a symlink or a device into a plain file (and, as root, follow
// a link planted in a writable directory): both are refused and left as they were.
TEST_F(FilesTest, ASymlinkOrASpecialFileIsRefusedAndLeftAlone) {
    write_file_atomically(path("target"), "keep\n");
    ASSERT_EQ(::symlink(path("target").c_str(), path("link").c_str()), 0);
    EXPECT_THAT(error_of([&] { write_file_atomically(path("link"), "new\n"); }),
                HasSubstr("cannot write " + path("link") + ": it is a symbolic link"));
    EXPECT_EQ(read_file(path("target")), "keep\n");
    EXPECT_TRUE(fs::is_symlink(path("link")));
    EXPECT_THAT(error_of([&] { write_file_atomically("/dev/null", "x"); }), HasSubstr("it is not a regular file"));
    ASSERT_EQ(::mkfifo(path("fifo").c_str(), 0600), 0);
    EXPECT_THAT(error_of([&] { write_file_atomically(path("fifo"), "x"); }), HasSubstr("it is not a regular file"));
    EXPECT_EQ(entries(), (std::vector<std::string>{"fifo", "link", "target"})) << "no temp file left";
}

TEST_F(FilesTest, TempFilesOfAKilledWriterAreCleanedUpByTheNextWrite) {
    write_file_atomically(path("cal.conf"), "old\n");
    const std::string stale = path(".cal.conf.AbC123");
    const std::string fresh = path(".cal.conf.XyZ789");  // maybe a live writer: kept
    write_file_atomically(stale, "half");
    write_file_atomically(fresh, "half");
    const auto old_time = fs::file_time_type::clock::now() - std::chrono::minutes(5);
    fs::last_write_time(stale, old_time);
    write_file_atomically(path("cal.conf"), "new\n");
    EXPECT_EQ(entries(), (std::vector<std::string>{".cal.conf.XyZ789", "cal.conf"}));
}

// The error of `action`, which must come within two seconds. An open of a FIFO for reading
// blocks until a writer comes: on a timeout the FIFO gets a writer (which lets a blocked open
// through), so a regression fails the test instead of hanging it.
std::string prompt_error_of(const std::string& fifo, const std::function<void()>& action) {
    auto result = std::async(std::launch::async, [&] { return error_of(action); });
    if (result.wait_for(std::chrono::seconds(2)) == std::future_status::ready) return result.get();
    ADD_FAILURE() << "still blocked after 2 s (opening the FIFO " << fifo << ")";
    const int writer = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
    if (writer >= 0) ::close(writer);
    return result.get();
}

// A FIFO at a path magcald reads blocked the open (before the bus was joined at start-up, or
// inside the event loop on ReloadCalibration): anything but a regular file is refused at once,
// its kind named.
TEST_F(FilesTest, AFifoIsRefusedAtOnceNamingItsKind) {
    ASSERT_EQ(::mkfifo(path("cal.conf").c_str(), 0600), 0);
    EXPECT_THAT(prompt_error_of(path("cal.conf"), [&] { read_file(path("cal.conf")); }),
                HasSubstr(path("cal.conf") + " is a FIFO, not a regular file"));
    EXPECT_THAT(prompt_error_of(path("cal.conf"), [&] { load_calibration(path("cal.conf")); }),
                HasSubstr("is a FIFO, not a regular file"));
    // The .bak copy read the old file first: a FIFO there blocked SetCalibration too.
    EXPECT_THAT(prompt_error_of(path("cal.conf"),
                                [&] { save_calibration(path("cal.conf"), sample_calibration(1.5), true); }),
                HasSubstr("is a FIFO, not a regular file"));
    EXPECT_EQ(entries(), std::vector<std::string>{"cal.conf"}) << "no .bak, no temp file";
    EXPECT_TRUE(fs::is_fifo(path("cal.conf")));
}

TEST_F(FilesTest, ADirectoryADeviceOrASocketIsRefusedNamingItsKind) {
    fs::create_directory(path("cal.conf"));
    EXPECT_THAT(error_of([&] { read_file(path("cal.conf")); }),
                HasSubstr(path("cal.conf") + " is a directory, not a regular file"));
    EXPECT_THAT(error_of([&] { read_file("/dev/null"); }),
                HasSubstr("/dev/null is a character device, not a regular file"));
    const int sock = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    ASSERT_GE(sock, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    const std::string socket_path = path("sock");
    ASSERT_LT(socket_path.size(), sizeof(address.sun_path));
    std::copy(socket_path.begin(), socket_path.end(), address.sun_path);
    ASSERT_EQ(::bind(sock, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0);
    // open() of a socket fails (ENXIO) rather than blocking: still refused, with the reason.
    EXPECT_THAT(error_of([&] { read_file(socket_path); }), HasSubstr(socket_path));
    ::close(sock);
}

TEST_F(FilesTest, ReadsHaveASizeLimitSoAWrongPathCannotGrowTheProcess) {
    // /dev/zero is endless: refused for what it is, before a byte is read.
    EXPECT_THAT(error_of([&] { read_file("/dev/zero", 1 << 16); }),
                HasSubstr("/dev/zero is a character device, not a regular file"));
    write_file_atomically(path("big"), std::string(1 << 17, 'x'));
    EXPECT_THAT(error_of([&] { read_file(path("big"), 1 << 16); }),
                HasSubstr(path("big") + " is larger than 65536 bytes: not a file magcald reads"));
    write_file_atomically(path("exact"), std::string(100, 'x'));
    EXPECT_EQ(read_file(path("exact"), 100).size(), 100u);
    EXPECT_THROW(read_file(path("exact"), 99), Error);
}

TEST_F(FilesTest, SaveAndLoadCalibration) {
    save_calibration(path("cal.conf"), sample_calibration(1.5));
    const Calibration back = load_calibration(path("cal.conf"));
    EXPECT_EQ(back.method, CalibrationMethod::SixFace);
    EXPECT_EQ(back.offset_ut, Eigen::Vector3d(1.5, -2, 3));
    EXPECT_EQ(entries(), std::vector<std::string>{"cal.conf"});
}

TEST_F(FilesTest, BackupKeepsThePreviousCalibration) {
    save_calibration(path("cal.conf"), sample_calibration(1.0));
    ::chmod(path("cal.conf").c_str(), 0640);
    save_calibration(path("cal.conf"), sample_calibration(2.0), /*keep_backup=*/true);
    EXPECT_EQ(load_calibration(path("cal.conf")).offset_ut.x(), 2.0);
    EXPECT_EQ(load_calibration(path("cal.conf.bak")).offset_ut.x(), 1.0);
    EXPECT_EQ(mode_of(path("cal.conf")), 0640u);  // an existing file keeps its mode
    EXPECT_EQ(mode_of(path("cal.conf.bak")), 0640u);
    EXPECT_EQ((entries()), (std::vector<std::string>{"cal.conf", "cal.conf.bak"}));
}

TEST_F(FilesTest, BackupOfNothingIsNoBackup) {
    save_calibration(path("cal.conf"), sample_calibration(1.0), /*keep_backup=*/true);
    EXPECT_EQ(entries(), std::vector<std::string>{"cal.conf"});
}

TEST_F(FilesTest, InvalidCalibrationIsRefusedAndOldFileKept) {
    save_calibration(path("cal.conf"), sample_calibration(1.0));
    Calibration bad = sample_calibration(1.0);
    bad.matrix.setZero();
    const std::string message = error_of([&] { save_calibration(path("cal.conf"), bad, true); });
    EXPECT_THAT(message, HasSubstr("singular"));
    EXPECT_EQ(load_calibration(path("cal.conf")).offset_ut.x(), 1.0);
    EXPECT_EQ(entries(), std::vector<std::string>{"cal.conf"});
}

TEST_F(FilesTest, LoadNamesThePathOnParseErrors) {
    write_file_atomically(path("cal.conf"), "[Calibration]\nMethod=seed\nBogus=1\n");
    EXPECT_THAT(error_of([&] { load_calibration(path("cal.conf")); }),
                HasSubstr(path("cal.conf") + ":3: unknown key 'Bogus'"));
}

}  // namespace
}  // namespace magcald::io
