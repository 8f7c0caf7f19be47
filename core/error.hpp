#pragma once
// Errors that say what went wrong and where: a config key, an action index, a file offset.
#include <cstdint>
#include <stdexcept>
#include <string>

namespace sapps {

// Generic failure with context (file, operation).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A configuration value is unknown, of the wrong type, or out of range.
// The CLI maps it to exit code 2.
class ConfigError : public Error {
 public:
  ConfigError(std::string key, const std::string& message)
      : Error("config key '" + key + "': " + message), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

// An argument passed to a function (an action, a size) is invalid.
class InputError : public Error {
 public:
  using Error::Error;
};

// A file is missing, malformed or inconsistent with what was asked.
class FileError : public Error {
 public:
  using Error::Error;
};

// A file is malformed at a known byte: the CLI prints the offset beside the message.
class MalformedFileError : public FileError {
 public:
  MalformedFileError(const std::string& path, uint64_t offset, const std::string& what)
      : FileError(path + ": byte " + std::to_string(offset) + ": " + what), offset_(offset) {}
  uint64_t offset() const { return offset_; }

 private:
  uint64_t offset_;
};

}  // namespace sapps
