// SPDX-License-Identifier: GPL-3.0-or-later
#include "magcald/cli/commands.hpp"

int main(int argc, char** argv) { return magcald::cli::run_app(argc, argv); }
