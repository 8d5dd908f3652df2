#pragma once
// The tests' check of a refusal: `f` throws an InputError whose message is exactly `what`.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "grasp/error.hpp"

namespace fcgrasp::test {

inline void expect_input_error(const std::function<void()>& f, const std::string& what) {
    try {
        f();
        ADD_FAILURE() << "no InputError, expected: " << what;
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), what);
    }
}

}  // namespace fcgrasp::test
