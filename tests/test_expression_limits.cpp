// The limits that keep GiNaC's reader finite (generator/expression_limits.hpp): what a
// model writes is accepted, and each pathological form is refused by the text check
// before GiNaC sees it, or by the check of what GiNaC read.
#include <gtest/gtest.h>

#include <ginac/ginac.h>

#include <string>

#include "expression_limits.hpp"

namespace {

using ossicle::expression_text_problem;
using ossicle::parsed_expression_problem;

TEST(ExpressionLimits, WhatModelsWriteIsAccepted) {
  for (const char* text : {"m", "-L*A_2", "L^2", "x^-2", "x^(1/2)", "x^(-3/2)", "x ^ 2.5",
                           "(a+b)^2", "sin(q1)^2", "(x^2+y^2)^2", "sqrt(x^2+y^2)^3", "x^alpha",
                           "((x^2)^4)^8", "2^64", "m*L^2/12 + J"}) {
    EXPECT_EQ(expression_text_problem(text), "") << text;
  }
}

TEST(ExpressionLimits, PathologicalTextIsRefusedWithTheReason) {
  struct Case {
    std::string text, reason;
  };
  const Case kCases[] = {
      {std::string(40, '(') + "m" + std::string(40, ')'), "nested more than 32 deep"},
      {std::string(4001, 'm'), "4001 characters; expected at most 4000"},
      {"2^1000000000", "exponent after '2^'"},
      {"2^65", "exponent after '2^'"},
      {"x^(2*3)", "exponent after 'x^'"},
      {"x^(1/99)", "exponent after 'x^'"},
      {"2^abs(99999)", "exponent after '2^'"},
      {"2^2^2", "chained power"},
      {"((2^64)^64)^64", "powers of powers"},
      {"sin(x^16)^8", "powers of powers"},
  };
  for (const Case& c : kCases) {
    const std::string problem = expression_text_problem(c.text);
    EXPECT_NE(problem.find(c.reason), std::string::npos) << c.text.substr(0, 60) << ": " << problem;
  }
}

TEST(ExpressionLimits, ReadExpressionsBeyondTheLimitsAreRefused) {
  const GiNaC::symbol x("x"), a("a"), b("b"), c("c"), d("d"), e("e");
  EXPECT_EQ(parsed_expression_problem(pow(a + b, 2) * x), "");
  EXPECT_EQ(parsed_expression_problem(pow(a + b + c + d + e, 6)), "");  // 210 terms
  // x^40 * x^40 is x^80: each power is within the text limit, their product is not
  EXPECT_NE(parsed_expression_problem(pow(x, 40) * pow(x, 40)).find("exponent 80"), std::string::npos);
  // (a+b+c+d+e)^40 would expand to C(44, 4) = 135751 terms
  EXPECT_NE(parsed_expression_problem(pow(a + b + c + d + e, 40)).find("more than 100000 terms"),
            std::string::npos);
}

}  // namespace
