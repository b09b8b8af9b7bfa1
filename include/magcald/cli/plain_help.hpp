// The command line in plain words: help without CLI11's type jargon ("ENUM:value in {...}",
// "FLOAT:LSB_PER_GAUSS"), and a misspelt option answered with the option that was meant.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

namespace magcald::cli {

// Shows an option's value as a plain placeholder (N, NUMBER, NAME, TEXT), its default as
// "(default X)", and "(required)" / "(needs --x)" in words; wraps the help to the terminal's
// width (80 columns off a terminal) at spaces, each description in its column. Set it on the
// top-level app before the subcommands are added: they copy the parent's formatter when created.
class PlainFormatter : public CLI::Formatter {
public:
    std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode mode) const override;
    std::string make_option(const CLI::Option* option, bool is_positional) const override;
    std::string make_subcommand(const CLI::App* sub) const override;
    std::string make_option_opts(const CLI::Option* option) const override;

private:
    mutable std::size_t width_ = 80;  // of the help being made (make_help asks the terminal)
};

// One entry of a help list, wrapped to `width`: "  NAME" and the description beside it from
// `column` on (continuation lines there too), or below the name, indented, when the column is
// too narrow for the description's longest word (a path is never cut).
std::string help_entry(const std::string& name, const std::string& description, std::size_t column,
                       std::size_t width);

// The placeholder shown for a CLI11 type name: "ENUM:value in {a->0}" -> "NAME", "INT" -> "N".
std::string plain_value_label(const std::string& type_name);

// Edit distance between two option names (insertions, deletions, substitutions).
std::size_t edit_distance(const std::string& a, const std::string& b);

// For the arguments of one subcommand: the first long option it does not have, as a message
// naming it and, when one is close (a typo or a prefix), the option that was probably meant.
std::optional<std::string> unknown_option_message(const CLI::App& command, const std::vector<std::string>& args);

// A usage error of a subcommand as every one is told: "magcald calibrate: WHAT" and, on the next
// line, where its options are ("Run 'magcald calibrate --help' for its options.").
std::string usage_error_message(const std::string& command, const std::string& what);

// CLI11's words for a command-line error, in plain words where they name types ("--samples: 1
// required INT:... missing" -> "--samples needs a value"); the rest as CLI11 says them.
std::string plain_parse_error(const CLI::ParseError& error);

}  // namespace magcald::cli
