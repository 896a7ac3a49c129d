#pragma once
/// @file
/// Exceptions thrown by binpick. Library functions throw these for bad input and for files
/// that cannot be written or read; "nothing found" is not an error and is reported by an
/// empty Result instead. File system failures are IoError, never std::system_error.

#include <stdexcept>
#include <string>

namespace binpick {

/// Base of every exception binpick throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input: a missing, unreadable or malformed file, or an invalid value.
/// The message reads `source: field: problem`, naming the file (or "parameter") and the field.
class InputError : public Error {
 public:
  InputError(std::string source, std::string field, const std::string& problem)
      : Error(compose(source, field, problem)), source_(std::move(source)), field_(std::move(field)), problem_(problem) {}

  const std::string& source() const noexcept { return source_; }  ///< file path or "parameter"
  const std::string& field() const noexcept { return field_; }    ///< field name, may be empty
  const std::string& problem() const noexcept { return problem_; }

 private:
  static std::string compose(const std::string& source, const std::string& field, const std::string& problem) {
    std::string message = source;
    if (!field.empty()) message += ": " + field;
    return message + ": " + problem;
  }
  std::string source_;
  std::string field_;
  std::string problem_;
};

/// A file that exists (or is to be written) could not be read or written: a full disk, a
/// missing permission, a path that is a folder. Not the input's fault: the CLI exits 1.
/// The message reads `path: problem`.
class IoError : public Error {
 public:
  IoError(std::string path, const std::string& problem) : Error(path + ": " + problem), path_(std::move(path)) {}

  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

}  // namespace binpick
