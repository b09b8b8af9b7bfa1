#include "magcald/cli/plain_help.hpp"

#include "magcald/core/text.hpp"

#include <fmt/format.h>

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <numeric>
#include <sstream>

namespace magcald::cli {

std::string plain_value_label(const std::string& type_name) {
    std::string kind = type_name.substr(0, type_name.find(':'));  // returned by move when no label fits
    if (kind == "ENUM") return "NAME";
    if (kind == "INT" || kind == "UINT") return "N";
    if (kind == "FLOAT") return "NUMBER";
    return kind;
}

std::string PlainFormatter::make_option_opts(const CLI::Option* option) const {
    if (!option->get_option_text().empty()) return " " + option->get_option_text();
    std::ostringstream out;
    if (option->get_type_size() != 0 && !option->get_type_name().empty()) {
        out << " " << plain_value_label(option->get_type_name());
        if (option->get_expected_max() == CLI::detail::expected_max_vector_size) out << " ...";
        if (!option->get_default_str().empty()) out << " (default " << option->get_default_str() << ")";
        if (option->get_required()) out << " (required)";
    }
    for (const CLI::Option* needed : option->get_needs()) out << " (needs " << needed->get_name() << ")";
    for (const CLI::Option* excluded : option->get_excludes()) out << " (not with " << excluded->get_name() << ")";
    return out.str();
}

namespace {

// Help goes to standard output (--help) or standard error (bare `magcald`): the width of
// whichever is a terminal, asked each time; read elsewhere (a pager, a file), the 80 columns
// help is conventionally written for.
std::size_t help_width() {
    constexpr std::size_t kOffTerminalColumns = 80;
    for (const int fd : {STDOUT_FILENO, STDERR_FILENO}) {
        winsize size{};
        if (::ioctl(fd, TIOCGWINSZ, &size) == 0 && size.ws_col > 0) return size.ws_col;
    }
    return kOffTerminalColumns;
}

// The widest piece of `text` a line cannot break: a word, or an item of a list ("x,y,z" breaks
// after each comma, as wrap_text breaks a word too wide for the line).
std::size_t widest_unbreakable(const std::string& text) {
    std::size_t widest = 0;
    for (std::string_view word : split_whitespace(text)) {
        for (std::string_view item : split_fields(word, ',')) widest = std::max(widest, text_columns(item) + 1);
    }
    return widest;
}

// Every line but the first indented by `margin` columns.
std::string indent_continuations(const std::string& text, std::size_t margin) {
    std::string out;
    for (const char c : text) {
        out += c;
        if (c == '\n') out.append(margin, ' ');
    }
    return out;
}

}  // namespace

std::string help_entry(const std::string& name, const std::string& description, std::size_t column,
                       std::size_t width) {
    constexpr std::size_t kBelowNameMargin = 6;
    std::string out = wrap_text("  " + name, width);
    if (description.empty()) return out + "\n";
    // Beside the name in the column while the column leaves room for the longest word (a path);
    // else below the name, indented.
    std::size_t margin = std::min(column, width / 2);
    const bool below = widest_unbreakable(description) > width - margin;
    if (below) margin = std::min(kBelowNameMargin, width / 2);
    const std::size_t name_end = text_columns(out.substr(out.rfind('\n') + 1));
    if (below || name_end + 1 > margin || out.find('\n') != std::string::npos) {
        out += "\n" + std::string(margin, ' ');
    } else {
        out.append(margin - name_end, ' ');
    }
    return out + indent_continuations(wrap_text(description, width - margin), margin) + "\n";
}

std::string PlainFormatter::make_help(const CLI::App* app, std::string name, CLI::AppFormatMode mode) const {
    width_ = help_width();
    // The entries come wrapped from make_option and make_subcommand; the rest (the command's
    // description, the usage line) is wrapped here.
    return wrap_text(CLI::Formatter::make_help(app, std::move(name), mode), width_);
}

std::string PlainFormatter::make_option(const CLI::Option* option, bool is_positional) const {
    return help_entry(make_option_name(option, is_positional) + make_option_opts(option), make_option_desc(option),
                      get_column_width(), width_);
}

std::string PlainFormatter::make_subcommand(const CLI::App* sub) const {
    return help_entry(sub->get_display_name(true), sub->get_description(), get_column_width(), width_);
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    std::iota(row.begin(), row.end(), std::size_t{0});
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t substitution = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
            diagonal = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, substitution});
        }
    }
    return row[b.size()];
}

namespace {

std::vector<std::string> long_option_names(const CLI::App& command) {
    std::vector<std::string> names;
    for (const CLI::Option* option : command.get_options()) {
        for (const std::string& name : option->get_lnames()) names.push_back("--" + name);
    }
    return names;
}

// The closest known name: within two edits (a typo), or one the given text begins or ends.
std::optional<std::string> closest_option(const std::string& given, const std::vector<std::string>& names) {
    std::optional<std::string> best;
    std::size_t best_distance = 3;
    for (const std::string& name : names) {
        const std::size_t distance = edit_distance(given, name);
        if (distance < best_distance) best = name, best_distance = distance;
    }
    if (best) return best;
    for (const std::string& name : names) {
        if (name.starts_with(given) || given.starts_with(name)) return name;
    }
    return std::nullopt;
}

}  // namespace

std::optional<std::string> unknown_option_message(const CLI::App& command, const std::vector<std::string>& args) {
    const std::vector<std::string> names = long_option_names(command);
    for (const std::string& arg : args) {
        if (arg == "--") break;  // what follows is not an option
        if (!arg.starts_with("--") || arg.size() == 2) continue;
        const std::string name = arg.substr(0, arg.find('='));
        if (std::find(names.begin(), names.end(), name) != names.end()) continue;
        std::string message = fmt::format("there is no option {}", name);
        if (const auto meant = closest_option(name, names)) message += fmt::format("; did you mean {}?", *meant);
        return usage_error_message(command.get_name(), message);
    }
    return std::nullopt;
}

std::string usage_error_message(const std::string& command, const std::string& what) {
    return fmt::format("magcald {}: {}\nRun 'magcald {} --help' for its options.", command, what, command);
}

std::string plain_parse_error(const CLI::ParseError& error) {
    std::string what = error.what();
    // CLI11's "--samples: 1 required INT:10..100000 missing" (the value left off) names a type.
    if (error.get_name() == "ArgumentMismatch" && what.ends_with(" missing")) {
        if (const std::size_t colon = what.find(": "); colon != std::string::npos)
            return what.substr(0, colon) + " needs a value";
    }
    return what;
}

}  // namespace magcald::cli
