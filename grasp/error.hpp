#pragma once
/// The error every library of the project throws for bad input or bad parameters.
#include <stdexcept>
#include <string>

namespace fcgrasp {

/// Bad input or usage: the applications print `fcgrasp: error: <subject>: <message>` and exit 2.
/// `subject` names the file, stage or parameter; `message` says what is wrong and what would be
/// right, e.g. subject "half_angle_deg", message "= 95 must be in (0, 90)".
class InputError : public std::runtime_error {
  public:
    InputError(std::string subject, std::string message)
        : std::runtime_error(subject + ": " + message),
          subject_(std::move(subject)),
          message_(std::move(message)) {}
    const std::string& subject() const { return subject_; }
    const std::string& message() const { return message_; }

  private:
    std::string subject_;
    std::string message_;
};

/// A stage removed every point: bad input in a user's config (exit 2), but in a default pipeline
/// of `fcgrasp run FILE` a result (no grasp, this message as the reason).
class EmptyResultError : public InputError {
  public:
    using InputError::InputError;
};

}  // namespace fcgrasp
