#pragma once
// Status and Result: the error type at every boundary a user can reach (messages, files, flags).
#include <optional>
#include <string>
#include <utility>

namespace coral {

enum class StatusCode {
    kOk,
    kNoMap,
    kNotReady,
    kBadInput,
    kOverloaded,
    kTimeout,
    kInternal,
    kNotFound,
    kDenied
};

const char* ToString(StatusCode code);

class Status {
  public:
    Status() = default;
    Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

    static Status Ok() { return {}; }
    static Status BadInput(std::string m) { return {StatusCode::kBadInput, std::move(m)}; }
    static Status NotFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
    static Status NotReady(std::string m) { return {StatusCode::kNotReady, std::move(m)}; }
    static Status NoMap(std::string m) { return {StatusCode::kNoMap, std::move(m)}; }
    static Status Internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
    static Status Denied(std::string m) { return {StatusCode::kDenied, std::move(m)}; }
    static Status Overloaded(std::string m) { return {StatusCode::kOverloaded, std::move(m)}; }
    static Status Timeout(std::string m) { return {StatusCode::kTimeout, std::move(m)}; }

    bool ok() const { return code_ == StatusCode::kOk; }
    StatusCode code() const { return code_; }
    const std::string& message() const { return message_; }
    // "BAD_INPUT: image data is 10 bytes, expected 921600"
    std::string ToString() const;

  private:
    StatusCode code_ = StatusCode::kOk;
    std::string message_;
};

// A value or the Status explaining why there is none.
template <typename T>
class Result {
  public:
    Result(T value) : value_(std::move(value)) {}          // NOLINT: implicit by design
    Result(Status status) : status_(std::move(status)) {}  // NOLINT

    bool ok() const { return value_.has_value(); }
    const Status& status() const { return status_; }
    T& value() & { return *value_; }
    const T& value() const& { return *value_; }
    T&& value() && { return std::move(*value_); }
    T* operator->() { return &*value_; }
    const T* operator->() const { return &*value_; }
    T& operator*() { return *value_; }
    const T& operator*() const { return *value_; }

  private:
    std::optional<T> value_;
    Status status_;
};

// Throws std::runtime_error with the status text; for start-up paths only (config, model).
void ThrowIfError(const Status& status);
template <typename T>
T ValueOrThrow(Result<T> result) {
    ThrowIfError(result.status());
    return std::move(result).value();
}

}  // namespace coral
