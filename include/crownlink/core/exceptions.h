#pragma once
/// @file exceptions.h
/// Typed exceptions of the core library (after pmp-library's exceptions.h).
/// Bad input of any kind (files, parameters, landmarks, edits) throws InputError; the CLI maps it to
/// exit code 2. A numerical solve that cannot be carried out throws SolveError. A failed write throws
/// IoError. Internal invariants are asserts, not exceptions.
#include <stdexcept>
#include <string>

namespace crownlink {

/// Base class of every error CrownLink throws on purpose.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// The input (a file, a parameter, a landmark, an edit) is not acceptable. The message says what is
/// wrong and, where possible, what to do about it.
class InputError : public Error {
 public:
  explicit InputError(const std::string& what) : Error(what) {}
};

/// A numerical solve failed (singular system, no convergence where convergence is required).
class SolveError : public Error {
 public:
  explicit SolveError(const std::string& what) : Error(what) {}
};

/// Writing a file failed (permission, full disk). Nothing half-written is left behind.
class IoError : public Error {
 public:
  explicit IoError(const std::string& what) : Error(what) {}
};

}  // namespace crownlink
