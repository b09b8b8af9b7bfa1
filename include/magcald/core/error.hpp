// Errors carry the whole story in words (what, where, why); front ends print them once.
#pragma once

#include <stdexcept>
#include <string>

namespace magcald {

// Base of every error magcald reports to a user. An errno may ride along, for callers that
// decide by it (0 when there is none).
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message, int error_number = 0)
        : std::runtime_error(message), errno_(error_number) {}
    int error_number() const { return errno_; }

private:
    int errno_;
};

// Bad input text: a CSV, calibration or config file, a command-line value.
class ParseError : public Error {
public:
    explicit ParseError(const std::string& message) : Error(message) {}
};

// A calibration fit refused its data (a face missing, too little vertical field, ...).
class FitError : public Error {
public:
    explicit FitError(const std::string& message) : Error(message) {}
};

}  // namespace magcald
