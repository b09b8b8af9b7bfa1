// For the tests of `magcald status`, `magcald watch` and the examples: a program started on
// the fixture's bus with its standard output and standard error in files, read while it runs,
// and JSON lines judged by Python's own parser (strict: NaN, Infinity refused).
#pragma once

#include "dbus_harness.hpp"

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace magcald::testing {

// A command line (argv) run in the background: stdout to NAME.out, stderr to NAME.err in `dir`.
class Background {
public:
    Background(const TempDir& dir, const std::string& name, const std::vector<std::string>& argv,
               const std::map<std::string, std::string>& env = {})
        : out_(dir.file(name + ".out")), err_(dir.file(name + ".err")) {
        std::string command = "exec";
        for (const std::string& word : argv) command += " " + shell_quote(word);
        command += " 2>" + shell_quote(err_);
        write_text(out_, "");
        write_text(err_, "");
        process_ = std::make_unique<Process>(std::vector<std::string>{"sh", "-c", command}, out_, env);
    }
    // The complete lines printed so far (a line still being written is left out).
    std::vector<std::string> lines() const {
        const std::string text = read_text(out_);
        std::vector<std::string> complete;
        std::size_t start = 0;
        for (std::size_t end = text.find('\n'); end != std::string::npos; end = text.find('\n', start)) {
            complete.push_back(text.substr(start, end - start));
            start = end + 1;
        }
        return complete;
    }
    std::string err() const { return read_text(err_); }
    const std::string& out_path() const { return out_; }
    bool wait_lines(std::size_t count, std::chrono::milliseconds timeout = std::chrono::seconds(15)) const {
        return eventually([&] { return lines().size() >= count; }, timeout);
    }
    bool wait_err(const std::string& text, std::chrono::milliseconds timeout = std::chrono::seconds(15)) const {
        return eventually([&] { return err().find(text) != std::string::npos; }, timeout);
    }
    Process& process() { return *process_; }

private:
    std::string out_;
    std::string err_;
    std::unique_ptr<Process> process_;
};

// `magcald watch ARGS --bus ADDRESS` on the fixture's bus.
inline std::unique_ptr<Background> start_watch(const DaemonFixture& f, const std::string& name,
                                               std::vector<std::string> args) {
    std::vector<std::string> argv{magcald_binary(), "watch", "--bus", f.address()};
    argv.insert(argv.end(), args.begin(), args.end());
    return std::make_unique<Background>(f.dir(), name, argv);
}

// Each complete line of `path` parsed by Python's json module (NaN and the infinities refused,
// as JSON does): for each object, each of `fields` as json.dumps prints it ("null" when absent
// or null). nullopt on a parse failure, with Python's words in *error. (One Python run for
// all: it takes most of a second to start on a loaded machine.)
using JsonFields = std::map<std::string, std::string>;
inline std::optional<std::vector<JsonFields>> json_fields(const std::string& path, const std::vector<std::string>& fields,
                                                         std::string* error = nullptr) {
    // Only the complete lines: the program may be writing the next one.
    const std::string text = read_text(path);
    const std::size_t end = text.rfind('\n');
    const std::string complete = path + ".complete";
    write_text(complete, end == std::string::npos ? std::string() : text.substr(0, end + 1));
    const std::string script =
        "import json, sys\n"
        "def refuse(word): raise ValueError('not JSON: ' + word)\n"
        "for n, line in enumerate(open(sys.argv[1]), 1):\n"
        "    try:\n"
        "        o = json.loads(line, parse_constant=refuse)\n"
        "    except ValueError as e:\n"
        "        sys.exit('line %d: %s: %r' % (n, e, line))\n"
        "    if not isinstance(o, dict): sys.exit('line %d is not an object' % n)\n"
        "    print('\\t'.join(json.dumps(o.get(f)) for f in sys.argv[2:]))\n";
    std::string command = "python3 -c " + shell_quote(script) + " " + shell_quote(complete);
    for (const std::string& field : fields) command += " " + shell_quote(field);
    const CommandResult r = run_command(command);
    if (r.exit_code != 0) {
        if (error) *error = r.err;
        return std::nullopt;
    }
    std::vector<JsonFields> objects;
    std::size_t start = 0;
    for (std::size_t line_end = r.out.find('\n'); line_end != std::string::npos; line_end = r.out.find('\n', start)) {
        const std::string line = r.out.substr(start, line_end - start);
        start = line_end + 1;
        JsonFields object;
        std::size_t from = 0;
        for (const std::string& field : fields) {
            const std::size_t tab = line.find('\t', from);
            object[field] = line.substr(from, tab == std::string::npos ? std::string::npos : tab - from);
            from = tab == std::string::npos ? line.size() : tab + 1;
        }
        objects.push_back(std::move(object));
    }
    return objects;
}

// The numbers `field` has in `objects` (nulls and absent fields left out).
inline std::vector<double> json_numbers(const std::vector<JsonFields>& objects, const std::string& field) {
    std::vector<double> numbers;
    for (const JsonFields& object : objects) {
        const auto found = object.find(field);
        if (found == object.end()) continue;
        const std::string& value = found->second;
        if (value != "null" && !value.empty() && value.front() != '"') numbers.push_back(std::stod(value));
    }
    return numbers;
}

}  // namespace magcald::testing
