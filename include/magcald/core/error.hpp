// Errors carry the whole story in words (what, where, why); front ends print them once.
#pragma once

#include <stdexcept>
#include <string>

namespace magcald {

// Base of every error magcald reports to a user.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Bad input text: a CSV, calibration or config file, a command-line value.
class ParseError : public Error {
public:
    using Error::Error;
};

// A calibration fit refused its data (a face missing, too little vertical field, ...).
class FitError : public Error {
public:
    using Error::Error;
};

}  // namespace magcald
